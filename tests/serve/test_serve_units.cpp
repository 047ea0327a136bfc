// slidelink serve's parts without a server: the input batches the page
// sends, their cutting into ImGui frames, the token and cookie, the frame codecs.
#include <doctest/doctest.h>
#include <imgui.h>
#include <turbojpeg.h>
#include <zlib.h>

#include <cstring>

#include <cstdio>
#include <filesystem>
#include <set>

#include "render/png_io.hpp"
#include "serve/codec.hpp"
#include "core/load.hpp"
#include "serve/guard.hpp"
#include "serve/input.hpp"
#include "serve/panel.hpp"
#include "serve/server.hpp"
#include "serve/session.hpp"

using namespace slidelink::serve;

TEST_SUITE("serve_units") {

TEST_CASE("an input batch: every event type, the size clamped to 1920x1080") {
  std::string err;
  const auto b = parse_batch(
      R"({"seq": 7, "size": [2560, 1440], "ev": [["m", 10.5, 20], ["b", 0, 1, 1], ["w", 0, -1.5],
          ["k", "Enter", 1, 0], ["k", "F13", 0], ["t", 50]]})",
      err);
  REQUIRE_MESSAGE(b, err);
  CHECK(b->seq == 7);
  CHECK(b->width == 1920);
  CHECK(b->height == 1080);
  REQUIRE(b->events.size() == 6);
  CHECK(b->events[0].kind == EventKind::move);
  CHECK(b->events[0].x == 10.5f);
  CHECK(b->events[1].kind == EventKind::button);
  CHECK(b->events[1].down);
  CHECK(b->events[1].mods == 1);
  CHECK(b->events[2].y == -1.5f);
  CHECK(b->events[3].code == ImGuiKey_Enter);
  CHECK(b->events[4].code == -1);  // a key ImGui does not use: kept for its modifiers only
  CHECK(b->events[5].code == '2');
}

TEST_CASE("malformed batches are refused with a reason") {
  const char* bad[] = {
      "",                                      // not JSON
      "{\"ev\": [[\"m\", 1]]}",                // a field missing
      "[1, 2]",                                // not an object
      "{\"seq\": -1}",                         // negative
      "{\"unknown\": 1}",                      // an unknown key
      "{\"ev\": [[\"m\", 1e300, 0]]}",         // out of range
      "{\"ev\": [[\"b\", 9, 1]]}",             // no such button
      "{\"ev\": [[\"b\", 0, 2]]}",             // down is 0 or 1
      "{\"ev\": [[\"t\", 55296]]}",            // a lone surrogate
      "{\"ev\": [[\"x\"]]}",                   // unknown type
      "{\"ev\": [[\"k\", 5, 1]]}",             // key name not a string
      "{\"size\": [0, 10]}",                   // empty view
      "{\"ev\": {\"m\": 1}}",                  // ev not an array
      "{\"seq\": 1",                           // truncated
  };
  for (const char* body : bad) {
    std::string err;
    CHECK_MESSAGE(!parse_batch(body, err), body);
    CHECK_MESSAGE(!err.empty(), body);
  }
  std::string many = "{\"ev\": [";
  for (std::size_t i = 0; i <= kMaxEvents; ++i) many += std::string(i ? "," : "") + "[\"m\",1,1]";
  many += "]}";
  std::string err;
  CHECK(!parse_batch(many, err));
  CHECK(err.find("more than") != std::string::npos);
  CHECK(!parse_batch(std::string(kMaxEventBytes + 1, ' '), err));
}

TEST_CASE("key names: the editing keys and the shortcut letters, nothing else") {
  CHECK(key_index("Tab") == ImGuiKey_Tab);
  CHECK(key_index("ArrowLeft") == ImGuiKey_LeftArrow);
  CHECK(key_index("Backspace") == ImGuiKey_Backspace);
  CHECK(key_index(" ") == ImGuiKey_Space);
  CHECK(key_index("a") == ImGuiKey_A);
  CHECK(key_index("Z") == ImGuiKey_Z);
  CHECK(key_index("b") == -1);
  CHECK(key_index("Control") == -1);
  CHECK(key_index("") == -1);
}

TEST_CASE("a press and its release land in different ImGui frames, in order") {
  ImGuiContext* ctx = ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  std::string err;
  // Move, press, drag (two moves), release, type "12", Enter down and up.
  const auto b = parse_batch(R"({"ev": [["m", 5, 5], ["b", 0, 1], ["m", 6, 5], ["m", 9, 5], ["b", 0, 0],
                                 ["t", 49], ["t", 50], ["k", "Enter", 1], ["k", "Enter", 0]]})",
                             err);
  REQUIRE(b);
  InputState in;
  std::size_t pos = 0;
  std::vector<std::string> frames;
  while (pos < b->events.size()) {
    pos = in.take_frame(b->events, pos);
    in.apply(io, 0.01f);
    char f[96];
    std::snprintf(f, sizeof f, "%g,%g %d %d %d", io.MousePos.x, io.MousePos.y, io.MouseDown[0] ? 1 : 0,
                  io.KeysDown[ImGuiKey_Enter] ? 1 : 0, io.InputQueueCharacters.Size);
    frames.emplace_back(f);
    io.InputQueueCharacters.resize(0);
  }
  const std::vector<std::string> expected = {
      "5,5 0 0 0",  // the hover
      "5,5 1 0 0",  // the press where the mouse was
      "9,5 1 0 0",  // the drag, moves coalesced
      "9,5 0 0 0",  // the release after the drag's last move
      "9,5 0 0 2",  // both characters at once
      "9,5 0 1 0",  // Enter
      "9,5 0 0 0",  // its release
  };
  CHECK(frames == expected);
  CHECK(io.DeltaTime == 0.01f);
  InputState outside;
  const auto leave = parse_batch(R"({"ev": [["m", -1, -1]]})", err);
  outside.take_frame(leave->events, 0);
  outside.apply(io, 0.01f);
  CHECK(io.MousePos.x == -FLT_MAX);
  ImGui::DestroyContext(ctx);
}

TEST_CASE("tokens: 128 random bits as 32 hex digits, compared whole") {
  std::set<std::string> seen;
  for (int i = 0; i < 64; ++i) {
    const std::string t = make_token();
    CHECK(t.size() == 32);
    CHECK(t.find_first_not_of("0123456789abcdef") == std::string::npos);
    seen.insert(t);
  }
  CHECK(seen.size() == 64);
  CHECK(same_token("abc", "abc"));
  CHECK(!same_token("abc", "abd"));
  CHECK(!same_token("abc", "abcd"));
  CHECK(!same_token("", "a"));
  CHECK(cookie_value("a=1; slidelink_token_80=xyz; b=2", "slidelink_token_80") == "xyz");
  CHECK(cookie_value("slidelink_token_8080=q", "slidelink_token_80").empty());
  CHECK(cookie_value("", "x").empty());
}

TEST_CASE("frame codecs: JPEG decodes to the picture within its loss, PNG exactly") {
  slidelink::render::Image img(64, 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      img.set(x, y, {static_cast<std::uint8_t>(x * 4), static_cast<std::uint8_t>(y * 5), 128, 255});
  std::string jpeg;
  FrameEncoder j(FrameCodec::jpeg, 90);
  j.encode(img, jpeg);
  CHECK(std::string(j.mime()) == "image/jpeg");
  tjhandle d = tjInitDecompress();
  int w = 0, h = 0, sub = 0, cs = 0;
  REQUIRE(tjDecompressHeader3(d, reinterpret_cast<const unsigned char*>(jpeg.data()), jpeg.size(), &w, &h, &sub, &cs) == 0);
  CHECK(w == 64);
  CHECK(h == 48);
  std::vector<unsigned char> rgb(static_cast<std::size_t>(w) * h * 3);
  REQUIRE(tjDecompress2(d, reinterpret_cast<const unsigned char*>(jpeg.data()), jpeg.size(), rgb.data(), w, 0, h,
                        TJPF_RGB, 0) == 0);
  tjDestroy(d);
  double err = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        err = std::max(err, std::abs(double(rgb[(y * w + x) * 3 + c]) - img.rgba[(y * w + x) * 4 + c]));
  CHECK(err < 24);  // a smooth gradient at quality 90

  std::string png;
  FrameEncoder p(FrameCodec::png, 90);
  p.encode(img, png);
  const auto path = std::filesystem::temp_directory_path() / "slidelink_serve_codec.png";
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    REQUIRE(f);
    std::fwrite(png.data(), 1, png.size(), f);
    std::fclose(f);
  }
  const slidelink::render::Image back = slidelink::render::read_png(path.string());
  std::filesystem::remove(path);
  REQUIRE(back.width == 64);
  bool same = true;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) same = same && colour_distance2(back.at(x, y), img.at(x, y)) == 0;
  CHECK(same);
  CHECK_THROWS(FrameEncoder(FrameCodec::jpeg, 0));
}

TEST_CASE("changed tiles: only the 32x32 tiles that differ, runs merged, and they rebuild the frame exactly") {
  using slidelink::render::Image;
  Image a(100, 70);  // not a multiple of the tile: edge tiles are partial
  for (std::size_t i = 0; i < a.rgba.size(); ++i) a.rgba[i] = static_cast<std::uint8_t>(i * 2654435761u >> 24);
  CHECK(changed_tiles(a, a).empty());
  Image b = a;
  b.set(5, 5, {1, 2, 3, 255});      // tile (0, 0)
  b.set(40, 10, {9, 9, 9, 255});    // tile (1, 0): merged with (0, 0)
  b.set(99, 69, {7, 7, 7, 255});    // the corner tile (3, 2): 4 x 6 px
  const auto r = changed_tiles(a, b);
  REQUIRE(r.size() == 2);
  CHECK((r[0].x == 0 && r[0].y == 0 && r[0].w == 64 && r[0].h == 32));
  CHECK((r[1].x == 96 && r[1].y == 64 && r[1].w == 4 && r[1].h == 6));
  CHECK_THROWS(changed_tiles(a, Image(10, 10)));

  std::string z;
  encode_tiles(b, r, z);
  std::vector<unsigned char> raw(1 << 16);
  uLongf n = raw.size();
  REQUIRE(uncompress(raw.data(), &n, reinterpret_cast<const Bytef*>(z.data()), z.size()) == Z_OK);
  raw.resize(n);
  auto u32 = [&](std::size_t o) { return raw[o] | raw[o + 1] << 8 | raw[o + 2] << 16 | std::uint32_t(raw[o + 3]) << 24; };
  auto u16 = [&](std::size_t o) { return static_cast<int>(raw[o] | raw[o + 1] << 8); };
  REQUIRE(std::memcmp(raw.data(), "SLT1", 4) == 0);
  CHECK(u32(4) == 100);
  CHECK(u32(8) == 70);
  REQUIRE(u32(12) == 2);
  Image c = a;  // the page's canvas: the frame before, then the tiles over it
  std::size_t off = 16 + 8 * 2;
  for (int k = 0; k < 2; ++k) {
    const int x = u16(16 + 8 * k), y = u16(18 + 8 * k), w = u16(20 + 8 * k), h = u16(22 + 8 * k);
    for (int row = 0; row < h; ++row, off += static_cast<std::size_t>(w) * 4)
      std::memcpy(&c.rgba[(static_cast<std::size_t>(y + row) * 100 + x) * 4], &raw[off], static_cast<std::size_t>(w) * 4);
  }
  CHECK(off == raw.size());
  CHECK(c.rgba == b.rgba);
}

TEST_CASE("Host: loopback names and the bound address only, so a rebound DNS name is refused") {
  const std::vector<std::string> local{"127.0.0.1", "192.168.7.9", "fe80::1", "box"};
  for (const char* h : {"127.0.0.1:8000", "localhost:8000", "LOCALHOST", "[::1]:8000", "127.0.0.2:1", "localhost"})
    CHECK_MESSAGE(host_allowed(h, "127.0.0.1", local), h);
  for (const char* h : {"evil.example:8000", "evil.example", "", "192.168.7.9:8000", "localhost.evil.example:1", "[::2]:1",
                        "127.0.0.1.evil.example"})
    CHECK_MESSAGE(!host_allowed(h, "127.0.0.1", local), h);
  CHECK(host_allowed("192.168.7.9:8000", "192.168.7.9", local));  // the bound address
  CHECK(!host_allowed("10.0.0.1:8000", "192.168.7.9", local));
  // Every interface: this machine's addresses and name, still no other name.
  CHECK(host_allowed("192.168.7.9:8000", "0.0.0.0", local));
  CHECK(host_allowed("box:8000", "0.0.0.0", local));
  CHECK(host_allowed("[fe80::1]:8000", "::", local));
  CHECK(!host_allowed("evil.example:8000", "0.0.0.0", local));
  CHECK(host_name("[::1]:80") == "::1");
  CHECK(host_name("a.b:80") == "a.b");
}

TEST_CASE("the URL names the address a reader can reach: the bound one, else a real interface's") {
  const std::vector<std::string> ifs{"127.0.0.1", "::1", "fe80::2", "10.1.2.3", "2001:db8::5"};
  CHECK(url_host("127.0.0.1", ifs) == "127.0.0.1");
  CHECK(url_host("::1", ifs) == "[::1]");
  CHECK(url_host("0.0.0.0", ifs) == "10.1.2.3");
  CHECK(url_host("::", ifs) == "10.1.2.3");
  CHECK(url_host("::", {"::1", "fe80::2", "2001:db8::5"}) == "[2001:db8::5]");
  CHECK(url_host("0.0.0.0", {"127.0.0.1"}) == "127.0.0.1");  // nothing else to name
  CHECK(is_loopback("127.9.9.9"));
  CHECK(is_loopback("::ffff:127.0.0.1"));
  CHECK(!is_loopback("0.0.0.0"));
  CHECK(!is_loopback("10.0.0.1"));
  CHECK(client_key("127.0.0.5") == client_key("::1"));
  CHECK(client_key("10.0.0.1") != client_key("10.0.0.2"));
}

TEST_CASE("what one run holds grows with its samples, and 500 s of Fig. 7 is over the default cap") {
  const std::string kCase = std::string(SLIDELINK_SOURCE_DIR) + "/cases/fig07_deploy_rotate.json";
  const slidelink::Model m4 = slidelink::load_case(kCase);
  const slidelink::Model m500 = slidelink::load_case(kCase, {"duration=500", "joints.slide.rate=0.001"});
  const double b4 = run_bytes(m4, 30), b500 = run_bytes(m500, 30);
  MESSAGE("fig07: 4 s " << b4 / 1e6 << " MB, 500 s " << b500 / 1e6 << " MB");
  CHECK(b500 > 100 * b4);
  CHECK(b4 < 5e6);                            // the paper's case is kept
  CHECK(b500 > SessionOptions{}.max_run_bytes);  // 100,001 samples are not (the server grew by 68 MB holding them)
}

TEST_CASE("an edited case's description says what changed, and the original's otherwise") {
  const nlohmann::json orig = nlohmann::json::parse(R"J({"name": "fig07", "description": "v = 0.3 m/s (paper Fig. 7)",
    "beam": {"elements": 4, "end_mass": 0.0}, "joints": {"slide": {"rate": 0.3}}, "solver": {"method": "radau"}})J");
  CHECK(describe_edit(orig, orig) == "v = 0.3 m/s (paper Fig. 7)");
  nlohmann::json e = orig;
  e["joints"]["slide"]["rate"] = 0.4;
  CHECK(describe_edit(orig, e) == "Edited: joints.slide.rate 0.3 -> 0.4 (from: v = 0.3 m/s (paper Fig. 7))");
  e["beam"]["transition_element"] = "free_segment";
  e["solver"].erase("method");
  e["description"] = "ignored";
  const std::string d = describe_edit(orig, e);
  CHECK(d.find("beam.transition_element = free_segment") != std::string::npos);
  CHECK(d.find("solver.method back to its default") != std::string::npos);
  CHECK(d.find("ignored") == std::string::npos);
  for (int i = 0; i < 6; ++i) e["beam"][std::string(1, static_cast<char>('a' + i))] = i;
  CHECK(describe_edit(orig, e).find("more") != std::string::npos);  // bounded: the first four, then a count
}

TEST_CASE("the timeline's label is the time of the frame shown, as the overlay's") {
  slidelink::render::RunRecord r{slidelink::load_case(std::string(SLIDELINK_SOURCE_DIR) + "/cases/fig07_deploy_rotate.json"),
                                 0.005, std::vector<slidelink::render::FrameState>(801), true, ""};
  for (std::size_t k = 0; k < r.frames.size(); ++k) r.frames[k].t = 0.005 * static_cast<double>(k);
  CHECK(time_label(r, 3.012) == "t = 3.010 s");  // the slider's own value read 3.012
  CHECK(time_label(r, 3.0135) == "t = 3.015 s");
  CHECK(time_label(r, 9.0) == "t = 4.000 s");
  CHECK(time_label(r, -1.0) == "t = 0.000 s");
}

}  // TEST_SUITE
