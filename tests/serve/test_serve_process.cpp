// `slidelink serve` as a process, without a browser: the one line it prints,
// the token, malformed and oversized requests, an idle server's frames and
// CPU, 100 idle connections, a recording against `slidelink run`, and
// SIGTERM in the middle of a recording.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "serve/guard.hpp"

#include <httplib.h>  // last: its <resolv.h> defines _res

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

const std::string kBin = SLIDELINK_BINARY;
const std::string kCase = std::string(SLIDELINK_SOURCE_DIR) + "/cases/fig07_deploy_rotate.json";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A temporary directory of the test's own.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("slidelink_serve_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

// utime + stime of a process [s].
double cpu_seconds(pid_t pid) {
  std::string s = slurp("/proc/" + std::to_string(pid) + "/stat");
  std::istringstream in(s.substr(s.rfind(')') + 2));
  std::string f;
  double ut = 0, st = 0;
  for (int i = 3; i <= 15 && in >> f; ++i) {
    if (i == 14) ut = std::stod(f);
    if (i == 15) st = std::stod(f);
  }
  return (ut + st) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// slidelink serve, started with `args`; its stdout read through a pipe.
struct Server {
  pid_t pid = -1;
  int out = -1;
  std::string stdout_text, url, token, host;
  int port = 0;

  // `err_path`: a file for its stderr (else the test's).
  explicit Server(const std::vector<std::string>& args, const std::string& err_path = "") {
    int p[2];
    REQUIRE(::pipe(p) == 0);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, p[1], 1);
    if (!err_path.empty()) posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addclose(&fa, p[0]);
    std::vector<std::string> argv_s{kBin, "serve"};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    REQUIRE(posix_spawn(&pid, kBin.c_str(), &fa, nullptr, argv.data(), environ) == 0);
    posix_spawn_file_actions_destroy(&fa);
    ::close(p[1]);
    out = p[0];
  }
  // Reads stdout until the first line (or the end); false on timeout.
  bool read_line(double timeout_s = 60.0) {
    const auto t_end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (stdout_text.find('\n') == std::string::npos && Clock::now() < t_end) {
      pollfd pf{out, POLLIN, 0};
      if (::poll(&pf, 1, 100) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(out, buf, sizeof buf);
      if (n <= 0) break;
      stdout_text.append(buf, static_cast<std::size_t>(n));
    }
    // "serving http://HOST:PORT/?token=<32 hex>\n" (no std::regex: GCC 12 warns inside it under ASan)
    const std::string scheme = "serving http://", mid = "/?token=";
    const std::size_t eol = stdout_text.find('\n');
    if (stdout_text.rfind(scheme, 0) != 0 || eol == std::string::npos) return false;
    const std::size_t m = stdout_text.find(mid, scheme.size());
    if (m == std::string::npos || m > eol) return false;
    const std::size_t colon = stdout_text.rfind(':', m);
    if (colon == std::string::npos || colon < scheme.size()) return false;
    host = stdout_text.substr(scheme.size(), colon - scheme.size());
    const std::string head = stdout_text.substr(0, colon + 1);
    if (m == head.size()) return false;
    const std::string digits = stdout_text.substr(head.size(), m - head.size());
    const std::string tok = stdout_text.substr(m + mid.size(), eol - m - mid.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 5) return false;
    if (tok.size() != 32 || tok.find_first_not_of("0123456789abcdef") != std::string::npos) return false;
    port = std::stoi(digits);
    token = tok;
    url = "http://" + host + ":" + std::to_string(port) + "/?token=" + token;
    return true;
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(30, 0);
    return c;
  }
  httplib::Headers auth() const { return {{"Authorization", "token " + token}}; }
  json status() const {
    auto r = client().Get("/status", auth());
    REQUIRE(r);
    REQUIRE(r->status == 200);
    return json::parse(r->body);
  }
  // Sends `sig`, reads the rest of stdout, returns the exit status (-1: did not exit in time).
  int stop(int sig, double timeout_s = 30.0) {
    ::kill(pid, sig);
    const auto t_end = Clock::now() + std::chrono::duration<double>(timeout_s);
    int st = 0;
    while (Clock::now() < t_end) {
      const pid_t r = ::waitpid(pid, &st, WNOHANG);
      if (r == pid) {
        pid = -1;
        char buf[256];
        ssize_t n;
        while ((n = ::read(out, buf, sizeof buf)) > 0) stdout_text.append(buf, static_cast<std::size_t>(n));
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
  ~Server() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
    if (out >= 0) ::close(out);
  }
};

// A raw request on a fresh connection; the status code of the answer (0: none).
int raw_status(int port, const std::string& request) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return ::close(s), 0;
  (void)!::write(s, request.data(), request.size());
  std::string got;
  char buf[512];
  pollfd pf{s, POLLIN, 0};
  while (got.find("\r\n") == std::string::npos && ::poll(&pf, 1, 10000) > 0) {
    const ssize_t n = ::read(s, buf, sizeof buf);
    if (n <= 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  ::close(s);
  return got.rfind("HTTP/1.1 ", 0) == 0 ? std::stoi(got.substr(9, 3)) : 0;
}

// A connection to the server on loopback (-1: refused).
int connect_to(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return ::close(s), -1;
  return s;
}

// Whether the server closed `fd` (read gives 0 or an error) within `ms`; what it sent is appended to `got`.
bool closed_within(int fd, int ms, std::string* got = nullptr) {
  const auto t_end = Clock::now() + std::chrono::milliseconds(ms);
  char buf[4096];
  while (Clock::now() < t_end) {
    pollfd pf{fd, POLLIN, 0};
    const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(t_end - Clock::now()).count());
    if (::poll(&pf, 1, std::max(1, left)) <= 0) continue;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return true;
    if (got) got->append(buf, static_cast<std::size_t>(n));
  }
  return false;
}

// The status' error line, once the render thread has said one.
bool said(const json& st) { return st.contains("error") && st["error"].is_string() && !st["error"].get<std::string>().empty(); }

std::vector<fs::path> temporaries(const fs::path& dir) {
  std::vector<fs::path> t;
  if (!fs::exists(dir)) return t;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".part") != std::string::npos) t.push_back(e.path());
  return t;
}

}  // namespace

TEST_SUITE("serve_process") {

TEST_CASE("one line on stdout, the token on every request then in a cookie, SIGINT ends it with 0") {
  TempDir tmp("token");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE_MESSAGE(s.read_line(), s.stdout_text);
  auto c = s.client();
  for (const char* path : {"/", "/status", "/frame?after=0", "/download?id=1&kind=csv", "/nothing", "/?token=0"}) {
    auto r = c.Get(path);
    REQUIRE(r);
    CHECK_MESSAGE(r->status == 403, path);
  }
  auto wrong = c.Get("/status", {{"Authorization", "token " + std::string(32, '0')}});
  CHECK(wrong->status == 403);
  auto bad_cookie = c.Get("/status", {{"Cookie", "slidelink_token_" + std::to_string(s.port) + "=" + s.token + "x"}});
  CHECK(bad_cookie->status == 403);
  auto post = c.Post("/events", "{}", "application/json");
  CHECK(post->status == 403);

  auto page = c.Get("/?token=" + s.token);
  REQUIRE(page);
  CHECK(page->status == 200);
  CHECK(page->body.find("id=\"screen\"") != std::string::npos);
  const std::string set_cookie = page->get_header_value("Set-Cookie");
  CHECK(set_cookie.find("slidelink_token_" + std::to_string(s.port) + "=" + s.token) == 0);
  CHECK(set_cookie.find("HttpOnly") != std::string::npos);
  CHECK(set_cookie.find("SameSite=Strict") != std::string::npos);
  const std::string cookie = set_cookie.substr(0, set_cookie.find(';'));
  auto st = c.Get("/status", {{"Cookie", "other=1; " + cookie}});
  REQUIRE(st);
  CHECK(st->status == 200);
  CHECK(json::parse(st->body)["case"] == "fig07_deploy_rotate");
  auto cross = c.Post("/rerun", {{"Cookie", cookie}, {"Origin", "http://evil.example"}}, "", "text/plain");
  CHECK(cross->status == 403);

  CHECK(s.stop(SIGINT) == 0);
  CHECK(std::count(s.stdout_text.begin(), s.stdout_text.end(), '\n') == 1);
}

TEST_CASE("malformed requests get 400, oversized ones 413, nothing names a file") {
  TempDir tmp("malformed");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  auto c = s.client();
  const auto h = s.auth();
  struct Case {
    const char* body;
    int status;
  };
  for (const Case& k : {Case{"not json", 400}, Case{"{\"ev\": [[\"m\", \"x\", 1]]}", 400}, Case{"[]", 400},
                        Case{"{\"ev\": [[\"k\", \"Enter\", 7]]}", 400}, Case{"{\"seq\": 1, \"ev\": []}", 204}}) {
    auto r = c.Post("/events", h, k.body, "application/json");
    REQUIRE(r);
    CHECK_MESSAGE(r->status == k.status, k.body);
  }
  auto big = c.Post("/events", h, std::string(200 * 1024, ' '), "application/json");
  REQUIRE(big);
  CHECK(big->status == 413);
  for (const char* path : {"/frame?after=x", "/frame?after=1&ack=-1", "/download?id=../../etc/passwd&kind=csv",
                           "/download?id=1&kind=../../etc/passwd", "/download"}) {
    auto r = c.Get(path, h);
    REQUIRE(r);
    CHECK_MESSAGE(r->status == 400, path);
  }
  for (const char* path : {"/etc/passwd", "/../../etc/passwd", "/download?id=1&kind=csv", "/cases/fig07_deploy_rotate.json"}) {
    auto r = c.Get(path, h);
    REQUIRE(r);
    CHECK_MESSAGE(r->status == 404, path);
  }
  CHECK(raw_status(s.port, "BREW /pot HTCPCP/1.0\r\n\r\n") == 400);
  CHECK(raw_status(s.port, "GET / HTTP/9.9\r\n\r\n") == 400);
  CHECK(raw_status(s.port, std::string("\x01\x02\xff\r\n\r\n")) == 400);
  CHECK(raw_status(s.port, "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n\r\n") == 414);
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("an idle server renders no frames and uses under 1% of a core") {
  TempDir tmp("idle");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  // Until a page asks, nothing is drawn (the first run is simulated, not rendered).
  for (int i = 0; i < 300 && s.status()["runs"] == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  CHECK(s.status()["counters"]["renders"] == 0);
  auto f = s.client().Get("/frame?after=0", s.auth());
  REQUIRE(f);
  CHECK(f->status == 200);
  CHECK(f->get_header_value("Content-Type") == "image/jpeg");
  CHECK(f->get_header_value("X-Seq") == "1");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const json c0 = s.status()["counters"];
  CHECK(c0["renders"] >= 1);
  const double cpu0 = cpu_seconds(s.pid);
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const double cpu = (cpu_seconds(s.pid) - cpu0) / std::chrono::duration<double>(Clock::now() - t0).count();
  const json c1 = s.status()["counters"];
  CHECK(c1["renders"] == c0["renders"]);
  CHECK(c1["encodes"] == c0["encodes"]);
  CHECK(c1["imgui_frames"] == c0["imgui_frames"]);
  MESSAGE("idle server: " << 100 * cpu << "% of a core over 3 s");
  CHECK(cpu < 0.01);
  // A frame request with nothing new waits, then answers 204.
  const auto w0 = Clock::now();
  std::thread waiter([&] {
    auto r = s.client().Get("/frame?after=" + c1["encodes"].dump() + "&ack=0", s.auth());
    CHECK((!r || r->status == 204 || r->status == 200));
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  CHECK(s.status()["counters"]["renders"] == c0["renders"]);
  CHECK(s.stop(SIGTERM) == 0);  // also ends the waiting request
  waiter.join();
  CHECK(std::chrono::duration<double>(Clock::now() - w0).count() < 15.0);
}

TEST_CASE("100 idle connections do not stop the server from serving the page") {
  TempDir tmp("conns");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  std::vector<int> socks;
  const auto t_open = Clock::now();
  for (int i = 0; i < 100; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(s.port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    if (i % 2) (void)!::write(fd, "GET / HTTP/1.1\r\n", 16);  // half a request, never finished
    socks.push_back(fd);
  }
  const double open_s = std::chrono::duration<double>(Clock::now() - t_open).count();
  MESSAGE("100 connections opened in " << open_s << " s");
  CHECK(open_s < 2.0);  // a listen backlog of 5 (httplib's) made it 5 s: SYNs dropped and sent again after 1 s
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto t0 = Clock::now();
  auto r = s.client().Get("/?token=" + s.token);
  const double ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
  REQUIRE(r);
  CHECK(r->status == 200);
  CHECK(r->body.find("id=\"screen\"") != std::string::npos);
  MESSAGE("the page with 100 idle connections open: " << ms << " ms");
  CHECK(ms < 2000);
  for (int fd : socks) ::close(fd);
  const auto t1 = Clock::now();
  CHECK(s.stop(SIGTERM) == 0);
  MESSAGE("stopped in " << std::chrono::duration<double>(Clock::now() - t1).count() << " s");
}

TEST_CASE("a recording: its CSV is `slidelink run` of its case, byte for byte") {
  TempDir tmp("record");
  const fs::path out = tmp.path / "out";
  Server s({kCase, "--out", out.string(), "--set", "beam.end_mass=0.5"});
  REQUIRE(s.read_line());
  auto c = s.client();
  REQUIRE(c.Post("/events", s.auth(), R"({"seq": 1, "size": [640, 360]})", "application/json")->status == 204);
  REQUIRE(c.Get("/frame?after=0", s.auth())->status == 200);  // a view to record from
  json st;
  for (int i = 0; i < 600 && !(st = s.status()).contains("shown"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(c.Post("/record", s.auth(), "", "text/plain")->status == 202);
  for (int i = 0; i < 3000 && (st = s.status())["records"].empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(st["records"].size() == 1);
  const json& rec = st["records"][0];
  CHECK(rec["name"] == "fig07_deploy_rotate-001");
  auto csv = c.Get("/download?id=1&kind=csv", s.auth());
  auto cas = c.Get("/download?id=1&kind=json", s.auth());
  auto mp4 = c.Get("/download?id=1&kind=mp4", s.auth());
  REQUIRE((csv && cas && mp4));
  CHECK(csv->get_header_value("Content-Disposition") == "attachment; filename=\"fig07_deploy_rotate-001.csv\"");
  CHECK(mp4->body.substr(4, 4) == "ftyp");
  CHECK(csv->body == slurp(out / "fig07_deploy_rotate-001.csv"));
  const fs::path saved = tmp.path / "saved.json";
  std::ofstream(saved) << cas->body;
  CHECK(json::parse(cas->body)["beam"]["end_mass"] == 0.5);
  const fs::path again = tmp.path / "again.csv";
  REQUIRE(std::system((kBin + " run " + saved.string() + " --csv " + again.string() + " -q").c_str()) == 0);
  CHECK(csv->body.size() > 100000);
  CHECK(csv->body == slurp(again));
  CHECK(c.Get("/download?id=2&kind=csv", s.auth())->status == 404);
  CHECK(s.stop(SIGTERM) == 0);
  CHECK(temporaries(out).empty());
}

TEST_CASE("the panel by events alone: click the end mass, type 2, Enter in batches of their own, a rerun") {
  TempDir tmp("panel");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  auto c = s.client();
  REQUIRE(c.Post("/events", s.auth(), R"({"seq": 1, "size": [1280, 720]})", "application/json")->status == 204);
  REQUIRE(c.Get("/frame?after=0", s.auth())->status == 200);
  json st;
  for (int i = 0; i < 600 && !(st = s.status()).contains("shown"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  for (int i = 0; i < 600 && !(st = s.status())["layout"].contains("end_mass"); ++i) {
    c.Get("/frame?after=" + st["frame"].dump() + "&ack=0", s.auth());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  REQUIRE(st["layout"].contains("end_mass"));
  const json r = st["layout"]["end_mass"];
  const double x = r[0].get<double>() + 30, y = 0.5 * (r[1].get<double>() + r[3].get<double>());
  CHECK(st["shown"]["end_mass"] == 0.0);
  // Nobody waits for a frame: each batch is taken on its own, the press of
  // Enter in one and its release in the next (it was lost so).
  int seq = 1;
  for (const std::string& ev : {"[\"m\", " + std::to_string(x) + ", " + std::to_string(y) + "]", std::string("[\"b\", 0, 1, 0]"),
                               std::string("[\"b\", 0, 0, 0]"), std::string("[\"t\", 50]"),
                               std::string("[\"k\", \"Enter\", 1, 0]"), std::string("[\"k\", \"Enter\", 0, 0]")}) {
    const std::string body = "{\"seq\": " + std::to_string(++seq) + ", \"ev\": [" + ev + "]}";
    REQUIRE(c.Post("/events", s.auth(), body, "application/json")->status == 204);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
  }
  for (int i = 0; i < 3000 && !((st = s.status())["shown"]["end_mass"] == 2.0); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  CHECK_MESSAGE(st["shown"]["end_mass"] == 2.0, "status: error '" << st["error"] << "', runs " << st["runs"]
                                                     << ", running " << st["running"] << ", counters " << st["counters"]
                                                     << ", shown " << st["shown"] << ", draft beam " << st["draft"]["beam"]);
  CHECK(st["runs"] >= 2);
  CHECK(st["draft"]["beam"]["end_mass"] == 2.0);
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("SIGTERM in the middle of a recording leaves no temporary file") {
  TempDir tmp("sigterm");
  const fs::path out = tmp.path / "out";
  Server s({kCase, "--out", out.string()});
  REQUIRE(s.read_line());
  auto c = s.client();
  REQUIRE(c.Post("/events", s.auth(), R"({"seq": 1, "size": [1920, 1080]})", "application/json")->status == 204);
  REQUIRE(c.Get("/frame?after=0", s.auth())->status == 200);
  for (int i = 0; i < 600 && !s.status().contains("shown"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(c.Post("/record", s.auth(), "", "text/plain")->status == 202);
  bool seen = false;
  for (int i = 0; i < 4000 && !(seen = !temporaries(out).empty()); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE_MESSAGE(seen, "the MP4's temporary never appeared");
  CHECK(s.stop(SIGTERM) == 0);
  CHECK(temporaries(out).empty());
  for (const auto& e : fs::directory_iterator(out)) CHECK_MESSAGE(false, "left behind: " << e.path());
}

TEST_CASE("a case that does not load: exit 2 naming the key, nothing on stdout") {
  TempDir tmp("bad");
  const fs::path bad = tmp.path / "bad.json";
  std::string text = slurp(kCase);
  text.replace(text.find("\"EI\""), 4, "\"EJ\"");
  std::ofstream(bad) << text;
  Server s({bad.string()});
  CHECK(!s.read_line(30));
  CHECK(s.stdout_text.empty());
  CHECK(s.stop(0) == 2);  // signal 0: only waits
}

TEST_CASE("a chunked body over 64 KiB gets 413 before the server has read it all, on every POST") {
  TempDir tmp("chunked");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  for (const char* path : {"/events", "/rerun", "/nothing"}) {
    const int fd = connect_to(s.port);
    REQUIRE(fd >= 0);
    const std::string head = "POST " + std::string(path) + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(s.port) +
                             "\r\nAuthorization: token " + s.token +
                             "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
    REQUIRE(::send(fd, head.data(), head.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(head.size()));
    // 8 MB of chunks, never the last one: an answer before the body ends is one that did not wait for it.
    const std::string chunk = "4000\r\n" + std::string(0x4000, ' ') + "\r\n";
    std::string got;
    std::size_t sent = 0;
    const auto t_end = Clock::now() + std::chrono::seconds(4);
    while (got.find("\r\n") == std::string::npos && Clock::now() < t_end) {
      pollfd pf{fd, static_cast<short>(POLLIN | (sent < (8u << 20) ? POLLOUT : 0)), 0};
      if (::poll(&pf, 1, 100) <= 0) continue;
      if (pf.revents & POLLIN) {
        char buf[512];
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        got.append(buf, static_cast<std::size_t>(n));
      } else if (pf.revents & POLLOUT) {
        const ssize_t n = ::send(fd, chunk.data(), chunk.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) sent += static_cast<std::size_t>(n);
        else if (errno != EAGAIN) break;
      }
    }
    MESSAGE(std::string(path) << ": answered after " << sent / 1024 << " KiB sent: " << got.substr(0, got.find('\r')));
    CHECK_MESSAGE(got.rfind("HTTP/1.1 413", 0) == 0, path << ": " << got.substr(0, 40));
    CHECK(closed_within(fd, 3000));  // the rest of the body is not read as a next request
    ::close(fd);
  }
  // Another method's body would be read whole before any handler: refused unread.
  CHECK(raw_status(s.port, "PUT /events HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: token " + s.token +
                               "\r\nTransfer-Encoding: chunked\r\n\r\n4000\r\n") == 405);
  auto ok = s.client().Post("/events", s.auth(), "{\"seq\": 1}", "application/json");
  REQUIRE(ok);
  CHECK(ok->status == 204);
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("a request trickled a byte at a time is cut off at --request-timeout") {
  TempDir tmp("slowloris");
  Server s({kCase, "--out", (tmp.path / "out").string(), "--request-timeout", "1"});
  REQUIRE(s.read_line());
  const int fd = connect_to(s.port);
  REQUIRE(fd >= 0);
  const auto t0 = Clock::now();
  const std::string req = "GET /status HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: " + std::string(100, 'a');
  bool closed = false;
  for (std::size_t i = 0; i < req.size() && !closed; ++i) {  // a byte every 150 ms, each within the read timeout
    if (::send(fd, &req[i], 1, MSG_NOSIGNAL) != 1) break;
    closed = closed_within(fd, 150);
    if (std::chrono::duration<double>(Clock::now() - t0).count() > 5) break;
  }
  const double s_open = std::chrono::duration<double>(Clock::now() - t0).count();
  MESSAGE("a trickling request was cut after " << s_open << " s");
  CHECK(closed);
  CHECK(s_open > 0.8);
  CHECK(s_open < 2.5);
  ::close(fd);
  CHECK(s.status()["case"] == "fig07_deploy_rotate");  // and the server serves on
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("one client's connections are capped: a new one closes its oldest idle one; all busy, it is refused") {
  TempDir tmp("cap");
  Server s({kCase, "--out", (tmp.path / "out").string(), "--max-client-connections", "4"});
  REQUIRE(s.read_line());
  std::vector<int> slow;
  for (int i = 0; i < 4; ++i) {
    const int fd = connect_to(s.port);
    REQUIRE(fd >= 0);
    (void)!::write(fd, "GET / HTTP/1.1\r\n", 16);  // half a request, never finished
    slow.push_back(fd);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  auto r = s.client().Get("/?token=" + s.token);  // a fifth: the page loads
  REQUIRE(r);
  CHECK(r->status == 200);
  CHECK(closed_within(slow[0], 1000));  // the oldest made room
  for (int fd : slow) ::close(fd);
  // Four frame requests waiting in handlers are not evicted: a fifth connection is.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::vector<int> busy;
  const std::string wait = "GET /frame?after=1000000 HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: token " + s.token + "\r\n\r\n";
  for (int i = 0; i < 4; ++i) {
    const int fd = connect_to(s.port);
    REQUIRE(fd >= 0);
    (void)!::write(fd, wait.data(), wait.size());
    busy.push_back(fd);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int extra = connect_to(s.port);
  REQUIRE(extra >= 0);
  std::string got;
  CHECK(closed_within(extra, 1500, &got));
  CHECK(got.empty());
  for (int fd : busy) CHECK(!closed_within(fd, 0));
  ::close(extra);
  CHECK(s.stop(SIGTERM) == 0);
  for (int fd : busy) ::close(fd);
}

TEST_CASE("a Host that is not this server's name gets 403, token or cookie (DNS rebinding)") {
  TempDir tmp("host");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  auto c = s.client();
  const std::string port = std::to_string(s.port);
  auto evil = c.Get("/status", {{"Authorization", "token " + s.token}, {"Host", "evil.example:" + port}});
  REQUIRE(evil);
  CHECK(evil->status == 403);
  CHECK(evil->body.find("Host") != std::string::npos);
  auto page = c.Get("/?token=" + s.token, {{"Host", "evil.example:" + port}});
  CHECK(page->status == 403);
  CHECK(page->get_header_value("Set-Cookie").empty());
  const std::string cookie = "slidelink_token_" + port + "=" + s.token;
  auto post = c.Post("/rerun", {{"Cookie", cookie}, {"Host", "evil.example:" + port}, {"Origin", "http://evil.example:" + port}},
                     "", "text/plain");
  CHECK(post->status == 403);
  for (const std::string& h : {"localhost:" + port, "127.0.0.1:" + port}) {
    auto ok = c.Get("/status", {{"Authorization", "token " + s.token}, {"Host", h}});
    REQUIRE(ok);
    CHECK_MESSAGE(ok->status == 200, h);
  }
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("--bind 0.0.0.0 warns that the token crosses the network and prints an address of this machine") {
  TempDir tmp("bind");
  const fs::path err = tmp.path / "stderr.txt";
  // Reached here only over loopback; the port is open on every interface for the test's second.
  Server s({kCase, "--out", (tmp.path / "out").string(), "--bind", "0.0.0.0"}, err.string());
  REQUIRE_MESSAGE(s.read_line(), s.stdout_text);
  const std::vector<std::string> local = slidelink::serve::local_addresses();
  CHECK(s.host != "0.0.0.0");
  CHECK(std::find(local.begin(), local.end(), s.host) != local.end());
  bool other = false;
  for (const std::string& a : local) other = other || (a.find('.') != std::string::npos && !slidelink::serve::is_loopback(a));
  if (other) CHECK(!slidelink::serve::is_loopback(s.host));
  auto r = s.client().Get("/status", s.auth());
  REQUIRE(r);
  CHECK(r->status == 200);
  CHECK(s.stop(SIGTERM) == 0);
  const std::string e = slurp(err);
  CHECK(e.find("warning") != std::string::npos);
  CHECK(e.find("unencrypted") != std::string::npos);
  MESSAGE("printed " << s.host << "; stderr: " << e.substr(0, e.find('\n')));
}

TEST_CASE("a run too large to keep is refused naming duration and its size") {
  TempDir tmp("big");
  Server s({kCase, "--out", (tmp.path / "out").string(), "--set", "duration=500", "--set", "joints.slide.rate=0.001"});
  REQUIRE(s.read_line());
  json st;
  for (int i = 0; i < 500 && !said(st = s.status()); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  CHECK(st["runs"] == 1);
  REQUIRE(said(st));
  const std::string e = st["error"];
  MESSAGE(e);
  CHECK(e.rfind("duration: 100001 samples", 0) == 0);
  CHECK(e.find("MB") != std::string::npos);
  CHECK(e.find("--max-run-mb") != std::string::npos);
  CHECK(!st.contains("shown"));
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("a number beyond a double in the case: exit 2 naming beam.EI with its line and column") {
  TempDir tmp("overflow");
  const fs::path bad = tmp.path / "bad.json", err = tmp.path / "stderr.txt";
  std::string text = slurp(kCase);
  const std::size_t at = text.find("756.65");
  text.replace(at, 6, "1e999");
  std::ofstream(bad) << text;
  const std::string before = text.substr(0, at);
  const long line = 1 + std::count(before.begin(), before.end(), '\n');
  const long col = static_cast<long>(at - before.rfind('\n'));
  Server s({bad.string()}, err.string());
  CHECK(!s.read_line(30));
  CHECK(s.stop(0) == 2);
  const std::string e = slurp(err);
  MESSAGE(e);
  CHECK(e.find("beam.EI: 1e999") != std::string::npos);
  CHECK(e.find("line " + std::to_string(line) + ", column " + std::to_string(col)) != std::string::npos);
}

TEST_CASE("a long run can be cancelled: it stops at once and the panel says so") {
  TempDir tmp("cancel");
  // A run of minutes (the issue's n = 4096 took half an hour); cancelled within a second of starting.
  Server s({kCase, "--out", (tmp.path / "out").string(), "--set", "beam.elements=400"});
  REQUIRE(s.read_line());
  json st;
  for (int i = 0; i < 200 && !((st = s.status())["running"] == true && st["progress"] > 0.0); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(st["running"] == true);
  const auto t0 = Clock::now();
  REQUIRE(s.client().Post("/cancel", s.auth(), "", "text/plain")->status == 202);
  for (int i = 0; i < 250 && ((st = s.status())["running"] == true || !said(st)); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double ms = 1e3 * std::chrono::duration<double>(Clock::now() - t0).count();
  MESSAGE("cancelled in " << ms << " ms: " << st["error"]);
  CHECK(st["running"] == false);
  CHECK(ms < 2000);
  CHECK(st["error"].dump().find("cancelled") != std::string::npos);
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("a resize while a value is typed keeps the field open: the new size comes after Enter") {
  TempDir tmp("resize");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  auto c = s.client();
  REQUIRE(c.Post("/events", s.auth(), R"({"seq": 1, "size": [1280, 720]})", "application/json")->status == 204);
  REQUIRE(c.Get("/frame?after=0", s.auth())->status == 200);
  json st;
  for (int i = 0; i < 600 && !(st = s.status())["layout"].contains("end_mass"); ++i) {
    c.Get("/frame?after=" + st["frame"].dump() + "&ack=0", s.auth());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  REQUIRE(st["layout"].contains("end_mass"));
  const json r = st["layout"]["end_mass"];
  const double x = r[0].get<double>() + 30, y = 0.5 * (r[1].get<double>() + r[3].get<double>());
  // The size frames are drawn at once the input is in (a few frame requests: the settling frames).
  auto frame_size = [&] {
    for (int i = 0; i < 5; ++i) {
      c.Get("/frame?after=" + s.status()["frame"].dump() + "&ack=0", s.auth());
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
    return s.status()["view"].dump();
  };
  int seq = 1;
  auto send = [&](const std::string& evs, const std::string& size = "") {
    const std::string body = "{\"seq\": " + std::to_string(++seq) + (size.empty() ? "" : ", \"size\": " + size) + ", \"ev\": [" + evs + "]}";
    REQUIRE(c.Post("/events", s.auth(), body, "application/json")->status == 204);
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
  };
  send("[\"m\", " + std::to_string(x) + ", " + std::to_string(y) + "]");
  send("[\"b\", 0, 1, 0]");
  send("[\"b\", 0, 0, 0]");
  send("[\"t\", 51]");  // "3" typed, not yet Entered
  const int runs = s.status()["runs"];
  send("", "[900, 600]");
  CHECK(frame_size() == "[1280,720]");  // the field stays open at the size it was opened in
  CHECK(s.status()["runs"] == runs);       // and nothing was committed by the resize
  send("[\"k\", \"Enter\", 1, 0]");
  send("[\"k\", \"Enter\", 0, 0]");
  for (int i = 0; i < 300 && !((st = s.status()).contains("shown") && st["shown"]["end_mass"] == 3.0); ++i) {
    c.Get("/frame?after=" + st["frame"].dump() + "&ack=0", s.auth());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  CHECK(st["shown"]["end_mass"] == 3.0);  // the typed value, committed by Enter
  CHECK(frame_size() == "[900,600]");   // then the new size
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("each page's view has its own size: another's, even 100000x100000, changes no other") {
  TempDir tmp("views");
  Server s({kCase, "--out", (tmp.path / "out").string()});
  REQUIRE(s.read_line());
  auto c = s.client();
  REQUIRE(c.Post("/events", s.auth(), R"({"seq": 1, "view": "a", "size": [640, 360]})", "application/json")->status == 204);
  auto fa = c.Get("/frame?view=a&after=0", s.auth());
  REQUIRE(fa);
  REQUIRE(fa->status == 200);
  REQUIRE(c.Post("/events", s.auth(), R"({"seq": 1, "view": "b", "size": [100000, 100000]})", "application/json")->status == 204);
  auto fb = c.Get("/frame?view=b&after=0", s.auth());
  REQUIRE(fb);
  REQUIRE(fb->status == 200);
  auto view = [&](const std::string& v) {
    auto r = c.Get("/status?view=" + v, s.auth());
    REQUIRE(r);
    return json::parse(r->body)["view"].dump();
  };
  CHECK(view("b") == "[1920,1080]");  // clamped, for b alone
  // a's next frame (the time moved by b's rerun request: every view redraws) is still a's size.
  REQUIRE(c.Post("/rerun", s.auth(), "", "text/plain")->status == 202);
  auto fa2 = c.Get("/frame?view=a&after=" + fa->get_header_value("X-Seq"), s.auth());
  REQUIRE(fa2);
  CHECK(view("a") == "[640,360]");
  CHECK(c.Get("/frame?view=../x&after=0", s.auth())->status == 400);
  CHECK(c.Post("/events", s.auth(), R"({"view": "a b"})", "application/json")->status == 400);
  CHECK(s.stop(SIGTERM) == 0);
}

TEST_CASE("a run that fails says 'numerical failure' once") {
  TempDir tmp("failure");
  Server s({kCase, "--out", (tmp.path / "out").string(), "--set", "solver.max_steps=3"});
  REQUIRE(s.read_line());
  json st;
  for (int i = 0; i < 500 && !said(st = s.status()); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(said(st));
  const std::string e = st["error"];
  MESSAGE(e);
  CHECK(e.rfind("numerical failure", 0) == 0);
  CHECK(e.find("numerical failure: numerical failure") == std::string::npos);
  CHECK(e.find("numerical failure", 1) == std::string::npos);
  CHECK(s.stop(SIGTERM) == 0);
}

}  // TEST_SUITE
