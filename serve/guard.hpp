#pragma once
// What the server accepts before any handler runs (issue 33): the Host
// header (DNS rebinding), the address the URL names, who counts as one
// client for the cap on connections. Pure functions, for the unit tests.

#include <string>
#include <vector>

namespace slidelink::serve {

// 127.0.0.0/8, ::1 and ::ffff:127.x.y.z (numeric, without brackets).
bool is_loopback(const std::string& addr);
// 0.0.0.0, :: or "": every interface.
bool is_wildcard(const std::string& bind);

// The host of a Host header without its port, brackets removed ("[::1]:80" -> "::1").
std::string host_name(const std::string& host_header);

// Hosts a request may name: loopback names, the bound address and, when
// bound to every interface, `local` (this machine's addresses and name).
// Lower case compared; a name a DNS server could point here is refused.
bool host_allowed(const std::string& host_header, const std::string& bind, const std::vector<std::string>& local);

// The host part of the printed URL: the bound address, or for a wildcard
// bind the first address of `interfaces` that is not loopback (IPv4 first).
std::string url_host(const std::string& bind, const std::vector<std::string>& interfaces);

// Peers counted together for the per-client cap: every loopback address is one client.
std::string client_key(const std::string& peer);

// This machine's interface addresses (numeric) and its host name.
std::vector<std::string> local_addresses();

}  // namespace slidelink::serve
