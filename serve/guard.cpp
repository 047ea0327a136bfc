#include "serve/guard.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netdb.h>
#include <netinet/in.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>

namespace slidelink::serve {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

bool is_loopback(const std::string& addr) {
  in_addr a4{};
  in6_addr a6{};
  if (::inet_pton(AF_INET, addr.c_str(), &a4) == 1) return (ntohl(a4.s_addr) >> 24) == 127;
  if (::inet_pton(AF_INET6, addr.c_str(), &a6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&a6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&a6) && a6.s6_addr[12] == 127;
  }
  return false;
}

bool is_wildcard(const std::string& bind) { return bind.empty() || bind == "0.0.0.0" || bind == "::"; }

std::string host_name(const std::string& h) {
  if (!h.empty() && h[0] == '[') {
    const std::size_t e = h.find(']');
    return e == std::string::npos ? "" : h.substr(1, e - 1);
  }
  const std::size_t c = h.find(':');
  // Two colons: an IPv6 literal without brackets (not valid in Host, refused below as a name).
  if (c != std::string::npos && h.find(':', c + 1) == std::string::npos) return h.substr(0, c);
  return h;
}

bool host_allowed(const std::string& header, const std::string& bind, const std::vector<std::string>& local) {
  const std::string h = lower(host_name(header));
  if (h.empty()) return false;
  if (h == "localhost" || is_loopback(h)) return true;
  std::string b = lower(bind);
  if (!b.empty() && b.front() == '[') b = host_name(b);
  if (!is_wildcard(b) && h == b) return true;
  if (is_wildcard(b))
    return std::any_of(local.begin(), local.end(), [&](const std::string& a) { return lower(a) == h; });
  return false;
}

std::string url_host(const std::string& bind, const std::vector<std::string>& interfaces) {
  auto bracket = [](const std::string& a) { return a.find(':') != std::string::npos ? "[" + a + "]" : a; };
  if (!is_wildcard(bind)) return bracket(bind);
  in_addr a4{};
  in6_addr a6{};
  for (const std::string& a : interfaces)  // IPv4 first: what a reader types most easily
    if (::inet_pton(AF_INET, a.c_str(), &a4) == 1 && !is_loopback(a)) return a;
  if (bind == "::")
    for (const std::string& a : interfaces)
      if (::inet_pton(AF_INET6, a.c_str(), &a6) == 1 && !is_loopback(a) && !IN6_IS_ADDR_LINKLOCAL(&a6)) return bracket(a);
  return bind == "::" ? "[::1]" : "127.0.0.1";  // no other interface: only loopback reaches it
}

std::string client_key(const std::string& peer) { return is_loopback(peer) ? "loopback" : peer; }

std::vector<std::string> local_addresses() {
  std::vector<std::string> out;
  ifaddrs* ifs = nullptr;
  if (::getifaddrs(&ifs) == 0) {
    for (const ifaddrs* i = ifs; i; i = i->ifa_next) {
      if (!i->ifa_addr || (i->ifa_addr->sa_family != AF_INET && i->ifa_addr->sa_family != AF_INET6)) continue;
      char buf[NI_MAXHOST];
      const socklen_t len = i->ifa_addr->sa_family == AF_INET ? sizeof(sockaddr_in) : sizeof(sockaddr_in6);
      if (::getnameinfo(i->ifa_addr, len, buf, sizeof buf, nullptr, 0, NI_NUMERICHOST) != 0) continue;
      std::string a = buf;
      a = a.substr(0, a.find('%'));  // fe80::1%eth0: the zone is not part of a Host header
      if (std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
    }
    ::freeifaddrs(ifs);
  }
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) == 0 && name[0]) out.emplace_back(name);
  return out;
}

}  // namespace slidelink::serve
