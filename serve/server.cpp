#include "serve/server.hpp"

// Eigen (through core/) before httplib.h: it brings <resolv.h>, whose _res
// macro breaks Eigen's headers read after it (hence also no unity batch).
#include "core/load.hpp"
#include "serve/guard.hpp"
#include "serve/page.hpp"
#include "serve/session.hpp"

#include <httplib.h>
#include <netdb.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <netinet/in.h>
#include <sys/random.h>
#include <sys/socket.h>

#include <atomic>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <list>
#include <map>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace slidelink::serve {

namespace {

// Workers for connections: every open page holds one in a frame request, an
// idle connection holds one until its read timeout. More than the 100
// concurrent connections the server must stand and still serve the page.
constexpr int kWorkers = 160;
constexpr std::chrono::seconds kFrameWait{20};  // a frame request's longest wait (the page asks again)

int fail(const std::string& msg, int code) {
  std::fprintf(stderr, "slidelink serve: error: %s\n", msg.c_str());
  return code;
}

bool parse_u64(const std::string& s, std::uint64_t& v) {
  if (s.empty() || s.size() > 20) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

void plain(httplib::Response& res, int status, const std::string& text) {
  res.status = status;
  res.set_content(text + "\n", "text/plain; charset=utf-8");
}

// httplib listens with a backlog of 5: a burst of connections (a page's
// six, a hundred idle ones) overflows it and the kernel drops SYNs, which come
// again a second later. Listening again on the bound socket widens it.
void widen_backlog(int port) {
  for (int fd = 0; fd < 1024; ++fd) {
    int listening = 0;
    socklen_t len = sizeof listening;
    sockaddr_storage a{};
    socklen_t alen = sizeof a;
    if (::getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &listening, &len) != 0 || !listening) continue;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &alen) != 0) continue;
    const int p = a.ss_family == AF_INET    ? ntohs(reinterpret_cast<sockaddr_in*>(&a)->sin_port)
                  : a.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&a)->sin6_port)
                                            : -1;
    if (p == port) ::listen(fd, SOMAXCONN);
  }
}

using Clock = std::chrono::steady_clock;

// One accepted connection as the guard sees it.
struct Conn {
  int fd = -1;
  std::string client;                  // client_key() of its peer
  Clock::time_point deadline;          // the request being read must have arrived by then
  std::atomic<bool> busy{false};       // in a handler (headers read): never evicted
  std::atomic<bool> evicted{false};
  bool close_after = false;            // an error answer, or a body left unread: no next request
};
thread_local Conn* tl_conn = nullptr;  // the worker's connection, for the handlers

// A socket stream whose reads end at the connection's deadline: a request
// trickled in a byte at a time (slowloris) is cut off, not waited for.
class DeadlineStream : public httplib::Stream {
 public:
  DeadlineStream(Conn& c, int read_ms, int write_ms) : c_(c), read_ms_(read_ms), write_ms_(write_ms) {}
  bool is_readable() const override { return wait(POLLIN, read_wait_ms()) > 0; }
  bool is_writable() const override {
    if (wait(POLLOUT, write_ms_) <= 0) return false;
    if (wait(POLLIN, 0) <= 0) return true;  // nothing to read: alive
    char b;
    return ::recv(c_.fd, &b, 1, MSG_PEEK | MSG_DONTWAIT) > 0;  // 0: the peer closed
  }
  ssize_t read(char* ptr, size_t size) override {
    if (off_ < len_) {
      const size_t n = std::min(size, len_ - off_);
      std::memcpy(ptr, buf_ + off_, n);
      off_ += n;
      return static_cast<ssize_t>(n);
    }
    if (!is_readable()) return -1;
    const ssize_t n = ::recv(c_.fd, buf_, sizeof buf_, 0);
    if (n <= 0) return n;
    off_ = 0, len_ = static_cast<size_t>(n);
    return read(ptr, size);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    return ::send(c_.fd, ptr, size, MSG_NOSIGNAL);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { name(true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { name(false, ip, port); }
  socket_t socket() const override { return c_.fd; }

 private:
  int read_wait_ms() const {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(c_.deadline - Clock::now()).count();
    return static_cast<int>(std::clamp<long long>(left, 0, read_ms_));
  }
  int wait(short ev, int ms) const {
    pollfd p{c_.fd, ev, 0};
    int r;
    while ((r = ::poll(&p, 1, ms)) < 0 && errno == EINTR) {}
    return r > 0 && (p.revents & (ev | POLLHUP | POLLERR)) ? 1 : r;
  }
  void name(bool peer, std::string& ip, int& port) const {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    const int r = peer ? ::getpeername(c_.fd, reinterpret_cast<sockaddr*>(&a), &len)
                       : ::getsockname(c_.fd, reinterpret_cast<sockaddr*>(&a), &len);
    char host[NI_MAXHOST], serv[NI_MAXSERV];
    if (r == 0 && ::getnameinfo(reinterpret_cast<sockaddr*>(&a), len, host, sizeof host, serv, sizeof serv,
                                NI_NUMERICHOST | NI_NUMERICSERV) == 0)
      ip = host, port = std::atoi(serv);
  }
  Conn& c_;
  int read_ms_, write_ms_;
  char buf_[4096];
  size_t off_ = 0, len_ = 0;
};

// httplib's server with a deadline on each request's headers and body and a
// cap on one client's connections: at the cap, a new connection closes that
// client's oldest one still reading a request or idle (a page's own requests
// get through slow ones); when all are in handlers, the new one is refused.
class GuardedServer : public httplib::Server {
 public:
  GuardedServer(double request_timeout_s, int max_per_client)
      : request_timeout_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(request_timeout_s))),
        cap_(static_cast<std::size_t>(max_per_client)) {}

 private:
  bool admit(Conn& c) {
    std::lock_guard lk(mu_);
    std::list<Conn*>& l = clients_[c.client];
    if (l.size() >= cap_) {
      Conn* victim = nullptr;
      for (Conn* o : l)
        if (!o->busy && !o->evicted) { victim = o; break; }
      if (!victim) return false;
      victim->evicted = true;
      ::shutdown(victim->fd, SHUT_RDWR);  // its worker sees the end and closes it (the fd stays its own)
    }
    l.push_back(&c);
    return true;
  }
  void leave(Conn& c) {
    std::lock_guard lk(mu_);
    auto it = clients_.find(c.client);
    it->second.remove(&c);
    if (it->second.empty()) clients_.erase(it);
  }
  bool wait_request(int fd) const {  // the next request's first byte, within the keep-alive time
    pollfd p{fd, POLLIN, 0};
    int r;
    while ((r = ::poll(&p, 1, static_cast<int>(1000 * keep_alive_timeout_sec_))) < 0 && errno == EINTR) {}
    return r > 0;
  }
  // After an answer with a body left unread (413): closing at once would
  // reset the connection and the client could lose the answer. Our side is
  // shut, and what the client still sends is read and dropped for a moment
  // (at most 250 ms, 4 MB) so that it reads the answer first.
  static void linger(int fd) {
    ::shutdown(fd, SHUT_WR);
    const auto end = Clock::now() + std::chrono::milliseconds(250);
    char buf[16384];
    for (std::size_t got = 0; got < (4u << 20) && Clock::now() < end;) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
  }
  // Replaces httplib's loop over one connection's requests (the same steps,
  // with DeadlineStream and the cap).
  bool process_and_close_socket(socket_t sock) override {
    Conn c;
    c.fd = sock;
    {
      std::string ip;
      int port = 0;
      c.deadline = Clock::now();
      DeadlineStream(c, 0, 0).get_remote_ip_and_port(ip, port);
      c.client = client_key(ip);
    }
    bool ret = false;
    if (admit(c)) {
      tl_conn = &c;
      const int read_ms = static_cast<int>(1000 * read_timeout_sec_ + read_timeout_usec_ / 1000);
      const int write_ms = static_cast<int>(1000 * write_timeout_sec_ + write_timeout_usec_ / 1000);
      for (std::size_t count = keep_alive_max_count_; svr_sock_ != INVALID_SOCKET && count > 0 && !c.evicted &&
                                                      wait_request(sock);
           --count) {
        c.deadline = Clock::now() + request_timeout_;
        DeadlineStream strm(c, read_ms, write_ms);
        bool closed = false;
        ret = process_request(strm, count == 1, closed, nullptr);
        c.busy = false;
        if (!ret || closed || c.close_after) break;
      }
      tl_conn = nullptr;
      leave(c);
      if (c.close_after) linger(sock);
    }
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return ret;
  }

  Clock::duration request_timeout_;
  std::size_t cap_;
  std::mutex mu_;
  std::map<std::string, std::list<Conn*>> clients_;
};

// A request body read whole, at most `limit` bytes (chunked or not), as an
// HTTP status: 0 when read, 413 when longer (the rest left unread: the
// connection then closes), 400 when it ended early.
int read_body(const httplib::ContentReader& reader, const httplib::Response& res, std::size_t limit, std::string& body) {
  bool over = false;
  const bool ok = reader([&](const char* data, std::size_t n) {
    if (body.size() + n > limit) return over = true, false;
    body.append(data, n);
    return true;
  });
  if (ok) return 0;
  if (tl_conn) tl_conn->close_after = true;
  return over || res.status == 413 ? 413 : 400;  // 413: a Content-Length over the limit (httplib's check)
}

}  // namespace

std::string make_token() {
  unsigned char b[16];
  std::size_t got = 0;
  while (got < sizeof b) {
    const ssize_t n = ::getrandom(b + got, sizeof b - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("getrandom failed");
    }
    got += static_cast<std::size_t>(n);
  }
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (unsigned char c : b) t += hex[c >> 4], t += hex[c & 15];
  return t;
}

bool same_token(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

std::string cookie_value(const std::string& header, const std::string& name) {
  std::size_t pos = 0;
  while (pos < header.size()) {
    const std::size_t end = std::min(header.find(';', pos), header.size());
    std::size_t a = pos;
    while (a < end && header[a] == ' ') ++a;
    const std::size_t eq = header.find('=', a);
    if (eq < end && header.compare(a, eq - a, name) == 0) return header.substr(eq + 1, end - eq - 1);
    pos = end + 1;
  }
  return "";
}

int serve_main(const app::ServeArgs& a) {
  if (a.port < 0 || a.port > 65535) return fail("--port must be in [0, 65535]", 2);
  if (a.frames != "jpeg" && a.frames != "png") return fail("--frames must be jpeg or png", 2);
  if (a.quality < 1 || a.quality > 100) return fail("--quality must be in [1, 100]", 2);
  if (a.deltas != "on" && a.deltas != "off") return fail("--deltas must be on or off", 2);
  if (!(a.request_timeout >= 0.1 && a.request_timeout <= 3600)) return fail("--request-timeout must be in [0.1, 3600] s", 2);
  if (a.max_client_connections < 1 || a.max_client_connections > kWorkers - 8)
    return fail("--max-client-connections must be in [1, " + std::to_string(kWorkers - 8) + "]", 2);
  if (!(a.max_run_mb >= 1 && a.max_run_mb <= 1e6)) return fail("--max-run-mb must be in [1, 1e6]", 2);
  std::shared_ptr<const nlohmann::json> source;
  std::string name;
  try {
    const Model m = load_case(a.case_path, a.sets);
    if (m.beam.discretisation == Discretisation::spectral)
      return fail("beam.discretisation: spectral runs are not drawn (plot and run take them)", 2);
    source = m.source;
    name = m.name;
  } catch (const LoadError& e) {
    return fail(e.what(), 2);
  }

  // The signals are taken by sigwait below: blocked here, before any thread
  // starts, so that every thread inherits the mask.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&stop_signals, s);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  const std::string token = make_token();
  SessionOptions so;
  so.out_dir = a.out;
  so.codec = a.frames == "png" ? FrameCodec::png : FrameCodec::jpeg;
  so.jpeg_quality = a.quality;
  so.deltas = a.deltas == "on";
  so.max_run_bytes = a.max_run_mb * 1e6;
  Session session(*source, name, so);

  GuardedServer svr(a.request_timeout, a.max_client_connections);
  svr.new_task_queue = [] { return new httplib::ThreadPool(kWorkers); };
  svr.set_tcp_nodelay(true);  // small responses (acks, frames' last segments) go out at once
  svr.set_payload_max_length(kMaxEventBytes);
  svr.set_read_timeout(5);
  svr.set_write_timeout(5);
  // httplib waits for a connection's next request by polling it (~75 polls and
  // sleeps a second, strace):
  // 1 s of that per idle connection keeps an idle server under 1% of a core.
  svr.set_keep_alive_timeout(1);
  int port = a.port;
  if (port == 0)
    port = svr.bind_to_any_port(a.bind);
  else if (!svr.bind_to_port(a.bind, port))
    port = -1;
  if (port <= 0) return fail("cannot listen on " + a.bind + ":" + std::to_string(a.port), 1);
  widen_backlog(port);
  const std::string cookie = "slidelink_token_" + std::to_string(port);  // cookies are per host, not per port
  const std::vector<std::string> local = local_addresses();

  svr.set_pre_routing_handler([&](const httplib::Request& req, httplib::Response& res) {
    if (tl_conn) tl_conn->busy = true;  // its headers are in: a handler's, not evicted for a new connection
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Referrer-Policy", "no-referrer");
    // A page of another name that resolves here (DNS rebinding) is not this
    // server, whatever its cookie: only loopback names and the bound address (as Jupyter).
    if (!host_allowed(req.get_header_value("Host"), a.bind, local)) {
      plain(res, 403, "403 Forbidden: Host '" + req.get_header_value("Host").substr(0, 64) +
                          "' is not this server's name (open the URL slidelink serve printed)");
      return httplib::Server::HandlerResponse::Handled;
    }
    // Only GET and POST are routed; any other method's body would be read whole before a handler.
    if (req.method != "GET" && req.method != "HEAD" && req.method != "POST") {
      plain(res, 405, "405 Method Not Allowed");
      return httplib::Server::HandlerResponse::Handled;
    }
    const std::string q = req.has_param("token") ? req.get_param_value("token") : "";
    const std::string c = cookie_value(req.get_header_value("Cookie"), cookie);
    const std::string h = req.get_header_value("Authorization");
    const bool ok = same_token(q, token) || same_token(c, token) ||
                    (h.rfind("token ", 0) == 0 && same_token(h.substr(6), token));
    if (!ok) {
      plain(res, 403, "403 Forbidden: open the URL slidelink serve printed (it carries the token)");
      return httplib::Server::HandlerResponse::Handled;
    }
    // A page of another site cannot post here with the cookie (SameSite), nor with an Origin of its own.
    const std::string origin = req.get_header_value("Origin");
    if (req.method == "POST" && !origin.empty() && origin != "http://" + req.get_header_value("Host")) {
      plain(res, 403, "403 Forbidden: cross-origin request");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (!q.empty())
      res.set_header("Set-Cookie", cookie + "=" + token + "; Path=/; HttpOnly; SameSite=Strict");
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // An error answer ends the connection: a body it did not read (a 403's,
  // a 413's) is not taken for the next request.
  svr.set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.status < 400) return;
    if (tl_conn) tl_conn->close_after = true;
    res.headers.erase("Keep-Alive");
    res.set_header("Connection", "close");
  });
  svr.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    plain(res, 500, "500 Internal Server Error");
  });
  svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    const char* what = res.status == 400 ? "Bad Request" : res.status == 404 ? "Not Found"
                       : res.status == 405 ? "Method Not Allowed" : res.status == 413 ? "Payload Too Large"
                       : res.status == 414 ? "URI Too Long" : "Error";
    if (res.body.empty()) plain(res, res.status, std::to_string(res.status) + " " + what);
  });

  svr.Get("/", [&](const httplib::Request&, httplib::Response& res) {
    res.set_header("Content-Security-Policy",
                   "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src 'self' blob:; "
                   "connect-src 'self'; media-src 'self'; frame-ancestors 'none'");
    res.set_content(kPageHtml, "text/html; charset=utf-8");
  });
  svr.Get("/frame", [&](const httplib::Request& req, httplib::Response& res) {
    std::uint64_t after = 0, ack = UINT64_MAX;
    const bool tiles = req.has_param("tiles") && req.get_param_value("tiles") == "1";
    const std::string view = req.get_param_value("view");
    if ((req.has_param("after") && !parse_u64(req.get_param_value("after"), after)) ||
        (req.has_param("ack") && !parse_u64(req.get_param_value("ack"), ack)) || !valid_view(view))
      return plain(res, 400, "400 Bad Request: after and ack are frame and event numbers, view a page's id");
    const FrameWait w = session.wait_frame(view, after, ack, kFrameWait);
    if (!w.frame) {
      res.set_header("X-Input", std::to_string(w.input));
      res.status = 204;
      return;
    }
    const Frame& f = *w.frame;
    char t[32];
    std::snprintf(t, sizeof t, "%.6f", f.t);
    res.set_header("X-Seq", std::to_string(f.seq));
    res.set_header("X-Input", std::to_string(f.input));
    res.set_header("X-Time", t);
    res.set_header("X-Run", std::to_string(f.run));
    res.set_header("X-Records", std::to_string(f.records));
    res.set_header("X-Cursor", f.cursor);
    std::snprintf(t, sizeof t, "%.2f/%.2f", f.render_ms, f.encode_ms);
    res.set_header("X-Cost-Ms", t);  // render/encode, for the measurements in docs/serve.md
    const auto sent_us = std::chrono::duration_cast<std::chrono::microseconds>(
                             std::chrono::system_clock::now().time_since_epoch()).count();
    res.set_header("X-Trace", std::to_string(f.recv_us) + "," + std::to_string(f.wake_us) + "," +
                                  std::to_string(f.drawn_us) + "," + std::to_string(f.encoded_us) + "," +
                                  std::to_string(sent_us));
    const FrameBody b = session.body(f, after, tiles);
    if (b.deflated) res.set_header("Content-Encoding", "deflate");
    res.set_header("X-Bytes", std::to_string(b.bytes->size()));  // on the wire
    res.set_content(*b.bytes, b.mime);
  });
  // Every POST reads its body through read_body: chunked or not, never more than kMaxEventBytes.
  svr.Post("/events", [&](const httplib::Request&, httplib::Response& res, const httplib::ContentReader& reader) {
    std::string body, err;
    if (const int st = read_body(reader, res, kMaxEventBytes, body))
      return plain(res, st, st == 413 ? "413 Payload Too Large: events are at most " + std::to_string(kMaxEventBytes) + " bytes"
                                      : "400 Bad Request: the body ended early");
    std::optional<InputBatch> b = parse_batch(body, err);
    if (!b) {
      std::fprintf(stderr, "slidelink serve: events refused (400): %s\n", err.c_str());
      return plain(res, 400, "400 Bad Request: " + err);
    }
    session.push(std::move(*b));
    res.status = 204;
  });
  svr.Get("/status", [&](const httplib::Request& req, httplib::Response& res) {
    const std::string view = req.get_param_value("view");
    if (!valid_view(view)) return plain(res, 400, "400 Bad Request: view is a page's id");
    res.set_content(session.status(view).dump(), "application/json");
  });
  auto bodiless = [&](void (Session::*action)()) {
    return [&, action](const httplib::Request&, httplib::Response& res, const httplib::ContentReader& reader) {
      std::string body;
      if (const int st = read_body(reader, res, kMaxEventBytes, body)) return plain(res, st, std::to_string(st));
      (session.*action)();
      res.status = 202;
    };
  };
  svr.Post("/rerun", bodiless(&Session::rerun));
  svr.Post("/record", bodiless(&Session::record));
  svr.Post("/cancel", bodiless(&Session::cancel));
  svr.Post(".*", [&](const httplib::Request&, httplib::Response& res, const httplib::ContentReader& reader) {
    std::string body;
    const int st = read_body(reader, res, kMaxEventBytes, body);
    plain(res, st ? st : 404, st ? std::to_string(st) : "404 Not Found");
  });
  svr.Get("/download", [&](const httplib::Request& req, httplib::Response& res) {
    std::uint64_t id = 0;
    const std::string kind = req.get_param_value("kind");
    if (!parse_u64(req.get_param_value("id"), id) || id > 1000000 || (kind != "csv" && kind != "mp4" && kind != "json"))
      return plain(res, 400, "400 Bad Request: download?id=N&kind=csv|mp4|json");
    const std::optional<Download> d = session.download(static_cast<int>(id), kind);
    if (!d) return plain(res, 404, "404 Not Found: no such recording");
    std::ifstream in(d->path, std::ios::binary);
    std::ostringstream body;
    if (!in || !(body << in.rdbuf())) return plain(res, 404, "404 Not Found: " + d->filename + " is gone from the disk");
    res.set_header("Content-Disposition", "attachment; filename=\"" + d->filename + "\"");
    res.set_content(body.str(), d->mime);
  });

  std::thread listener([&] { svr.listen_after_bind(); });
  if (!is_loopback(a.bind) && a.bind != "localhost")
    std::fprintf(stderr,
                 "slidelink serve: warning: listening on %s, not loopback: the token, the frames and the recordings "
                 "cross the network unencrypted, and whoever reads the URL drives this server. Prefer --bind 127.0.0.1 "
                 "with ssh -L %d:127.0.0.1:%d.\n",
                 is_wildcard(a.bind) ? (a.bind.empty() ? "every interface" : (a.bind + " (every interface)").c_str()) : a.bind.c_str(),
                 port, port);
  std::printf("serving http://%s:%d/?token=%s\n", url_host(a.bind, local).c_str(), port, token.c_str());
  std::fflush(stdout);

  int sig = 0;
  sigwait(&stop_signals, &sig);
  session.stop();  // wakes the frame requests; an unfinished recording leaves no file
  svr.stop();
  listener.join();
  std::fprintf(stderr, "slidelink serve: stopped by signal %d\n", sig);
  return 0;
}

}  // namespace slidelink::serve
