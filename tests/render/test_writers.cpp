// PNG and MP4 writers: round trips, decoding back, nothing left on failure.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <string_view>
#include <utility>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include "helpers.hpp"
#include "render/animation.hpp"
#include "render/frame_sink.hpp"
#include "render/png_io.hpp"
#include "render/yuv.hpp"

using namespace slidelink;
using namespace slidelink::render;
using namespace slidelink::render::test;

namespace {

Image flat(int w, int h, Rgba c) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.set(x, y, c);
  return img;
}

struct VideoInfo {
  int width = 0, height = 0;
  long frames = 0;          // decoded frames
  double duration = 0;      // stream duration [s]
  double fps = 0;           // avg_frame_rate
  std::string codec;
  int colorspace = -1, color_range = -1;
  double first_mean_y = 0;  // mean luma of the first decoded frame [0, 255]
  double first_mean_u = 0, first_mean_v = 0;  // mean chroma of the first frame [0, 255]
  long b_frames = 0;        // decoded frames coded as B pictures
  std::string x264_options; // x264's own record of its settings (its SEI): "cabac=1 ref=1 ..."
  double psnr_y = 0;        // luma PSNR against ref_y over all frames [dB], when given
  double first_shown = -1;  // presentation time of the first decoded frame [s]
  bool shown_in_order = true;  // presentation times strictly increase, frame to frame
  std::vector<std::string> boxes;  // the file's top-level boxes, in order
};

// Decodes every frame back through libavformat + libavcodec. ref_y: the
// source's luma planes (width x height each), one per frame.
VideoInfo probe(const std::string& path, const std::vector<std::vector<std::uint8_t>>* ref_y = nullptr) {
  VideoInfo v;
  AVFormatContext* fmt = nullptr;
  REQUIRE(avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) == 0);
  REQUIRE(avformat_find_stream_info(fmt, nullptr) >= 0);
  const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  REQUIRE(si >= 0);
  AVStream* st = fmt->streams[si];
  v.duration = st->duration * av_q2d(st->time_base);
  v.fps = av_q2d(st->avg_frame_rate);
  const AVCodec* dec = avcodec_find_decoder(st->codecpar->codec_id);
  REQUIRE(dec);
  v.codec = dec->name;
  AVCodecContext* ctx = avcodec_alloc_context3(dec);
  avcodec_parameters_to_context(ctx, st->codecpar);
  REQUIRE(avcodec_open2(ctx, dec, nullptr) == 0);
  AVPacket* pkt = av_packet_alloc();
  AVFrame* fr = av_frame_alloc();
  double sq = 0;
  long samples = 0;
  std::int64_t last_pts = 0;
  auto receive = [&] {
    while (avcodec_receive_frame(ctx, fr) == 0) {
      const std::int64_t pts = fr->best_effort_timestamp;
      if (v.frames == 0) v.first_shown = pts * av_q2d(st->time_base);
      else if (pts <= last_pts) v.shown_in_order = false;
      last_pts = pts;
      if (ref_y && v.frames < static_cast<long>(ref_y->size()))
        for (int y = 0; y < fr->height; ++y)
          for (int x = 0; x < fr->width; ++x) {
            const double d = double(fr->data[0][y * fr->linesize[0] + x]) - (*ref_y)[v.frames][y * fr->width + x];
            sq += d * d, ++samples;
          }
      if (v.frames == 0) {
        v.width = fr->width, v.height = fr->height;
        v.colorspace = fr->colorspace, v.color_range = fr->color_range;
        double sum = 0;
        for (int y = 0; y < fr->height; ++y)
          for (int x = 0; x < fr->width; ++x) sum += fr->data[0][y * fr->linesize[0] + x];
        v.first_mean_y = sum / (fr->width * fr->height);
        double su = 0, sv = 0;
        for (int y = 0; y < fr->height / 2; ++y)
          for (int x = 0; x < fr->width / 2; ++x)
            su += fr->data[1][y * fr->linesize[1] + x], sv += fr->data[2][y * fr->linesize[2] + x];
        v.first_mean_u = su / (fr->width * fr->height / 4), v.first_mean_v = sv / (fr->width * fr->height / 4);
      }
      if (fr->pict_type == AV_PICTURE_TYPE_B) ++v.b_frames;
      ++v.frames;
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == si && v.x264_options.empty()) {  // the SEI rides in the first packet
      const std::string_view d(reinterpret_cast<const char*>(pkt->data), pkt->size);
      const std::size_t at = d.find("options: ");
      if (at != d.npos) v.x264_options = " " + std::string(d.substr(at + 9, d.find('\0', at) - at - 9)) + " ";
    }
    if (pkt->stream_index == si) avcodec_send_packet(ctx, pkt);
    av_packet_unref(pkt);
    receive();
  }
  avcodec_send_packet(ctx, nullptr);
  receive();
  if (samples) v.psnr_y = sq > 0 ? 10 * std::log10(255.0 * 255.0 * samples / sq) : 99;
  std::ifstream file(path, std::ios::binary);
  for (std::uint8_t h[8]; file.read(reinterpret_cast<char*>(h), 8);) {  // 32-bit box sizes are enough here
    const std::uint32_t n = std::uint32_t(h[0]) << 24 | h[1] << 16 | h[2] << 8 | h[3];
    v.boxes.emplace_back(reinterpret_cast<const char*>(h + 4), 4);
    if (n < 8) break;
    file.seekg(n - 8, std::ios::cur);
  }
  av_frame_free(&fr);
  av_packet_free(&pkt);
  avcodec_free_context(&ctx);
  avformat_close_input(&fmt);
  return v;
}

// Throws on the n-th frame: a render that fails half way.
class FailingSink final : public FrameSink {
 public:
  FailingSink(std::unique_ptr<FrameSink> inner, int fail_at) : inner_(std::move(inner)), fail_at_(fail_at) {}
  void open(int w, int h, int fps) override { inner_->open(w, h, fps); }
  void write(const Image& f) override {
    if (n_++ == fail_at_) throw RenderError("disk full (simulated)");
    inner_->write(f);
  }
  void finish() override { inner_->finish(); }

 private:
  std::unique_ptr<FrameSink> inner_;
  int fail_at_, n_ = 0;
};

}  // namespace

TEST_SUITE("writers") {
  TEST_CASE("frame buffers: zeroed, huge-page aligned from 2 MB, copied and grown like any vector") {
    Image a(1280, 720);  // 3.7 MB: the big-page path
    REQUIRE(a.rgba.size() == 1280u * 720u * 4u);
    CHECK(std::all_of(a.rgba.begin(), a.rgba.end(), [](std::uint8_t b) { return b == 0; }));
#if !defined(__SANITIZE_ADDRESS__)
    CHECK(reinterpret_cast<std::uintptr_t>(a.rgba.data()) % (std::uintptr_t{1} << 21) == 0);
#endif
    a.set(1279, 719, {1, 2, 3, 4});
    Image b = a;  // a copy owns its own pages
    b.set(0, 0, {9, 9, 9, 9});
    CHECK(a.at(0, 0).r == 0);
    CHECK(b.at(1279, 719).b == 3);
    ByteBuffer small(100, 7);  // below 2 MB: operator new
    small.resize(3u << 20, 1);  // grown across the threshold, contents kept
    CHECK(small[99] == 7);
    CHECK(small.back() == 1);
    small.resize(10);
    small.shrink_to_fit();  // and back
    CHECK(small[9] == 7);
  }

  TEST_CASE("PNG round-trips exactly") {
    TempDir dir("png");
    Image img(37, 21);
    std::mt19937 rng(7);
    for (std::size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = i % 4 == 3 ? 255 : rng() & 0xff;
    const std::string path = (dir.path / "a.png").string();
    write_png(path, img);
    const Image back = read_png(path);
    REQUIRE(back.width == 37);
    REQUIRE(back.height == 21);
    CHECK(back.rgba == img.rgba);  // lossless, alpha opaque
    CHECK(dir.entries() == 1);     // no temporary left beside it
  }

  TEST_CASE("PNG rows: filter byte 0 then R, G, B of every pixel, at every width and height") {
    std::mt19937 rng(11);
    for (int w = 1; w <= 13; ++w)
      for (int h : {1, 2, 5}) {
        Image img(w, h);
        for (auto& b : img.rgba) b = static_cast<std::uint8_t>(rng());
        PngRows rows;
        rows.data.assign(7, 0xee);  // a reused buffer: its old bytes must not show
        pack_png_rows(img, rows);
        ByteBuffer want;  // built pixel by pixel, not by the code under test
        for (int y = 0; y < h; ++y) {
          want.push_back(0);
          for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) want.push_back(img.rgba[(static_cast<std::size_t>(y) * w + x) * 4 + c]);
        }
        CHECK(rows.width == w);
        CHECK(rows.height == h);
        CHECK_MESSAGE(rows.data == want, "w = " << w << ", h = " << h);
      }
  }

  TEST_CASE("a PNG that cannot be written leaves no file") {
    TempDir dir("pngfail");
    // Missing directories are created, so block the path with a plain file.
    std::ofstream(dir.path / "blocker") << "x";
    const std::string path = (dir.path / "blocker" / "a.png").string();
    CHECK_THROWS_AS(write_png(path, flat(8, 8, {1, 2, 3, 255})), RenderError);
    CHECK(!std::filesystem::exists(path));
    CHECK(dir.entries() == 1);  // only the blocker: no temporary left
  }

  TEST_CASE("PNG frame sequence: numbered files, removed when the render fails") {
    TempDir dir("seq");
    {
      PngSequenceSink sink((dir.path / "ok").string());
      sink.open(16, 8, 30);
      for (int k = 0; k < 3; ++k) sink.write(flat(16, 8, {static_cast<std::uint8_t>(80 * k), 0, 0, 255}));
      sink.finish();
    }
    CHECK(std::filesystem::exists(dir.path / "ok" / "frame_000002.png"));
    CHECK(read_png((dir.path / "ok" / "frame_000002.png").string()).at(3, 3).r == 160);
    {
      PngSequenceSink sink((dir.path / "bad").string());
      sink.open(16, 8, 30);
      sink.write(flat(16, 8, {}));
      // destroyed without finish(): a failed render
    }
    CHECK(std::filesystem::is_empty(dir.path / "bad"));
  }

  TEST_CASE("PNG frame sequence: a frame its worker cannot write fails the sequence, and nothing is left") {
    TempDir dir("seqfail");
    const auto out = dir.path / "frames";
    {
      PngSequenceSink sink(out.string(), 2);
      sink.open(16, 8, 30);
      // A directory where frame 1 goes: its rename fails on a worker thread.
      std::filesystem::create_directory(out / PngSequenceSink::frame_name(1));
      bool threw = false;
      try {
        for (int k = 0; k < 8; ++k) sink.write(flat(16, 8, {4, 5, 6, 255}));
        sink.finish();
      } catch (const RenderError&) {
        threw = true;
      }
      CHECK(threw);
    }
    // The frames written are gone and no temporary is left (the empty
    // blocker goes too: it has a frame's name).
    CHECK(std::filesystem::is_empty(out));
  }

  TEST_CASE("RGBA -> yuv420p: the fast path gives the portable loop's bytes") {
    std::mt19937 rng(11);
    for (int w : {2, 30, 32, 34, 66, 1280}) {
      const int h = 6;
      std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4);
      for (auto& b : rgba) b = static_cast<std::uint8_t>(rng());
      for (int i = 0; i < 8 && i < w; ++i) rgba[4 * i] = rgba[4 * i + 1] = rgba[4 * i + 2] = i % 2 ? 255 : 0;  // extremes
      const std::size_t n = static_cast<std::size_t>(w) * h * 3 / 2;
      std::vector<std::uint8_t> fast(n), ref(n);
      auto planes = [&](std::vector<std::uint8_t>& o, auto f) {
        std::uint8_t* y = o.data();
        std::uint8_t* u = y + static_cast<std::size_t>(w) * h;
        f(rgba.data(), w, h, y, w, u, w / 2, u + static_cast<std::size_t>(w / 2) * (h / 2), w / 2);
      };
      planes(fast, rgba_to_yuv420p_bt709);
      planes(ref, rgba_to_yuv420p_bt709_reference);
      CHECK_MESSAGE(fast == ref, "width " << w);
    }
    // The formula itself: white, black and pure red at BT.709 limited range.
    std::vector<std::uint8_t> px = {255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255};
    std::uint8_t y[4], u, v;
    rgba_to_yuv420p_bt709(px.data(), 2, 2, y, 2, &u, 1, &v, 1);
    CHECK(y[0] == 235);
    CHECK(u == 128);
    CHECK(v == 128);
    for (std::size_t i = 0; i < px.size(); i += 4) px[i] = 255, px[i + 1] = 0, px[i + 2] = 0;
    rgba_to_yuv420p_bt709(px.data(), 2, 2, y, 2, &u, 1, &v, 1);
    CHECK(y[0] == 63);   // 16 + 219 * 0.2126 = 62.6
    CHECK(u == 102);     // 128 - 112 * 0.2126 / 0.9278 = 102.3
    CHECK(v == 240);     // 128 + 112
  }
}

TEST_SUITE("mp4") {
  TEST_CASE("an MP4 decodes back with the right frame count, size, duration and colour tags") {
    TempDir dir("mp4");
    const std::string path = (dir.path / "v.mp4").string();
    const int W = 160, H = 96, fps = 30, N = 15;
    {
      auto sink = make_mp4_sink(path);
      sink->open(W, H, fps);
      for (int k = 0; k < N; ++k) sink->write(flat(W, H, {200, 50, 50, 255}));
      CHECK(!std::filesystem::exists(path));  // not before finish()
      sink->finish();
    }
    REQUIRE(std::filesystem::exists(path));
    CHECK(dir.entries() == 1);
    const VideoInfo v = probe(path);
    CHECK(v.codec == "h264");
    CHECK(v.frames == N);
    CHECK(v.width == W);
    CHECK(v.height == H);
    CHECK(v.fps == doctest::Approx(fps));
    CHECK(v.duration == doctest::Approx(static_cast<double>(N) / fps).epsilon(1e-3));
    CHECK(v.colorspace == AVCOL_SPC_BT709);
    CHECK(v.color_range == AVCOL_RANGE_MPEG);
    CHECK(v.first_shown == 0);
    CHECK(v.shown_in_order);
    CHECK(v.boxes == std::vector<std::string>{"ftyp", "moov", "mdat"});  // faststart: the index first
    // BT.709 limited range: Y = 16 + 219 (0.2126 R + 0.7152 G + 0.0722 B) / 255 = 86.3.
    CHECK(v.first_mean_y == doctest::Approx(86.3).epsilon(0.03));
    // Cb = 128 + 224/255 (B - Y') / 1.8556 = 112.9, Cr = 128 + 224/255 (R - Y') / 1.5748 = 193.9.
    CHECK(v.first_mean_u == doctest::Approx(112.9).epsilon(0.03));
    CHECK(v.first_mean_v == doctest::Approx(193.9).epsilon(0.03));
  }

  TEST_CASE("B-frames: none by default, the preset's with bframes = -1") {
    TempDir dir("mp4b");
    const int W = 160, H = 96, N = 30;
    auto encode = [&](const std::string& name, int bframes) {
      const std::string path = (dir.path / name).string();
      Mp4Options o;
      o.bframes = bframes;
      auto sink = make_mp4_sink(path, o);
      sink->open(W, H, 30);
      for (int k = 0; k < N; ++k) {  // a square moving 3 px a frame over a flat ground
        Image img = flat(W, H, {30, 40, 60, 255});
        for (int y = 30; y < 60; ++y)
          for (int x = 0; x < 24; ++x) img.set((x + 3 * k) % W, y, {230, 200, 40, 255});
        sink->write(img);
      }
      sink->finish();
      return probe(path);
    };
    const VideoInfo none = encode("default.mp4", Mp4Options{}.bframes);
    CHECK(none.frames == N);
    CHECK(none.b_frames == 0);
    const VideoInfo preset = encode("preset.mp4", -1);  // superfast: up to 3 B-frames
    CHECK(preset.frames == N);
    CHECK(preset.b_frames > 0);
    // Decoded out of order, shown in order from t = 0 for N frames (ctts and the edit list).
    for (const VideoInfo* v : {&none, &preset}) {
      CHECK(v->first_shown == 0);
      CHECK(v->shown_in_order);
      CHECK(v->duration == doctest::Approx(N / 30.0).epsilon(1e-3));
    }
  }

  TEST_CASE("rate control: a constant quantizer with no lowres analysis by default, CRF when asked") {
    // The default is what docs/log/rendering-passes.md ("Third pass") measured: at
    // equal size, PSNR as good as crf 20, in 0.6-0.7 of x264's time.
    TempDir dir("mp4rc");
    const int W = 192, H = 112, N = 24;
    std::vector<Image> src;
    std::vector<std::vector<std::uint8_t>> ref_y;
    for (int k = 0; k < N; ++k) {  // a square and a line moving over a still, ruled ground
      Image img = flat(W, H, {245, 245, 240, 255});
      for (int y = 8; y < H; y += 16)
        for (int x = 0; x < W; ++x) img.set(x, y, {120, 120, 130, 255});
      for (int y = 40; y < 70; ++y)
        for (int x = 0; x < 20; ++x) img.set((x + 2 * k) % W, y, {200, 40, 40, 255});
      for (int x = 0; x < W; ++x) img.set(x, 90 + (x * k / 37) % 12, {20, 60, 180, 255});
      std::vector<std::uint8_t> y(W * H), u(W * H / 4), v(W * H / 4);
      rgba_to_yuv420p_bt709(img.rgba.data(), W, H, y.data(), W, u.data(), W / 2, v.data(), W / 2);
      ref_y.push_back(std::move(y));
      src.push_back(std::move(img));
    }
    auto encode = [&](const std::string& name, const Mp4Options& o) {
      const std::string path = (dir.path / name).string();
      auto sink = make_mp4_sink(path, o);
      sink->open(W, H, 30);
      for (const Image& img : src) sink->write(img);
      sink->finish();
      const VideoInfo v = probe(path, &ref_y);
      MESSAGE(name << ": " << std::filesystem::file_size(path) << " bytes, luma " << v.psnr_y << " dB");
      return std::pair{v, std::filesystem::file_size(path)};
    };
    const auto [cqp, cqp_bytes] = encode("default.mp4", Mp4Options{});
    CHECK(cqp.frames == N);
    for (const std::string opt : {" rc=cqp ", " qp=21 ", " weightp=0 ", " scenecut=0 ", " bframes=0 ", " deblock=0:"}) {
      INFO("x264 options:", cqp.x264_options);
      CHECK(cqp.x264_options.find(opt) != std::string::npos);
    }
    Mp4Options crf;
    crf.crf = 20;
    const auto [cr, crf_bytes] = encode("crf.mp4", crf);
    CHECK(cr.x264_options.find(" rc=crf ") != std::string::npos);
    CHECK(cr.x264_options.find(" crf=20.0 ") != std::string::npos);
    CHECK(cqp.psnr_y > 40);
    CHECK(cr.psnr_y > 40);
    CHECK(cqp.psnr_y > cr.psnr_y - 1.0);
    CHECK(cqp_bytes < 1.3 * crf_bytes);
    Mp4Options fine;
    fine.qp = 12;  // finer quantizer: larger and closer
    const auto [fq, fine_bytes] = encode("qp12.mp4", fine);
    CHECK(fine_bytes > cqp_bytes);
    CHECK(fq.psnr_y > cqp.psnr_y + 3);
  }

  TEST_CASE("a failed render leaves no file") {
    TempDir dir("mp4fail");
    const std::string path = (dir.path / "v.mp4").string();
    SUBCASE("sink destroyed before finish") {
      auto sink = make_mp4_sink(path);
      sink->open(64, 32, 30);
      sink->write(flat(64, 32, {}));
      sink.reset();
    }
    SUBCASE("odd size rejected") {
      auto sink = make_mp4_sink(path);
      CHECK_THROWS_AS(sink->open(65, 32, 30), RenderError);
    }
    SUBCASE("writer fails half way through a render") {
      const Model m = fig04_model(0.5);
      const RunRecord run = record_run(m, 0.05);
      REQUIRE(run.ok);
      FailingSink sink(make_mp4_sink(path), 4);
      AnimationOptions opt;
      opt.width = 128, opt.height = 72;
      CHECK_THROWS_AS(render_animation(run, opt, sink), RenderError);
    }
    CHECK(!std::filesystem::exists(path));
    CHECK(dir.entries() == 0);
  }

  TEST_CASE("render_animation writes one frame per record frame") {
    TempDir dir("anim");
    const Model m = fig04_model(0.5);
    const RunRecord run = record_run(m, 1.0 / 20);
    REQUIRE(run.ok);
    REQUIRE(run.frames.size() == 11);
    const std::string path = (dir.path / "a.mp4").string();
    auto sink = make_mp4_sink(path);
    AnimationOptions opt;
    opt.width = 192, opt.height = 108, opt.fps = 20;
    const AnimationStats st = render_animation(run, opt, *sink);
    CHECK(st.frames == 11);
    const VideoInfo v = probe(path);
    CHECK(v.frames == 11);
    CHECK(v.width == 192);
    CHECK(v.duration == doctest::Approx(11.0 / 20).epsilon(1e-3));
  }
}
