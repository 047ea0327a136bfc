#include "serve/server.hpp"

// Eigen (through core/) before httplib.h: it brings <resolv.h>, whose _res
// macro breaks Eigen's headers read after it (hence also no unity batch).
#include "core/load.hpp"
#include "serve/page.hpp"
#include "serve/session.hpp"

#include <httplib.h>
#include <pthread.h>
#include <signal.h>
#include <netinet/in.h>
#include <sys/random.h>
#include <sys/socket.h>

#include <charconv>
#include <cstdio>
#include <fstream>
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

std::string url_host(const std::string& bind) {
  if (bind == "0.0.0.0" || bind.empty()) return "127.0.0.1";
  if (bind == "::") return "[::1]";
  return bind.find(':') != std::string::npos ? "[" + bind + "]" : bind;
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
  Session session(*source, name, so);

  httplib::Server svr;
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

  svr.set_pre_routing_handler([&](const httplib::Request& req, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Referrer-Policy", "no-referrer");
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
  svr.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    plain(res, 500, "500 Internal Server Error");
  });
  svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    const char* what = res.status == 400 ? "Bad Request" : res.status == 404 ? "Not Found"
                       : res.status == 413 ? "Payload Too Large" : res.status == 414 ? "URI Too Long" : "Error";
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
    if ((req.has_param("after") && !parse_u64(req.get_param_value("after"), after)) ||
        (req.has_param("ack") && !parse_u64(req.get_param_value("ack"), ack)))
      return plain(res, 400, "400 Bad Request: after and ack are frame and event numbers");
    const FrameWait w = session.wait_frame(after, ack, kFrameWait);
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
  svr.Post("/events", [&](const httplib::Request& req, httplib::Response& res) {
    std::string err;
    std::optional<InputBatch> b = parse_batch(req.body, err);
    if (!b) {
      std::fprintf(stderr, "slidelink serve: events refused (400): %s\n", err.c_str());
      return plain(res, 400, "400 Bad Request: " + err);
    }
    session.push(std::move(*b));
    res.status = 204;
  });
  svr.Get("/status", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(session.status().dump(), "application/json");
  });
  svr.Post("/rerun", [&](const httplib::Request&, httplib::Response& res) {
    session.rerun();
    res.status = 202;
  });
  svr.Post("/record", [&](const httplib::Request&, httplib::Response& res) {
    session.record();
    res.status = 202;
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
  std::printf("serving http://%s:%d/?token=%s\n", url_host(a.bind).c_str(), port, token.c_str());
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
