// Render/record benchmark: ms per 1280x720 frame for each stage and end to
// end, and the same frames drawn by matplotlib (Agg + FFMpegWriter / PNG) in
// the same run, as a ratio.
//
//   render_bench [CASE.json] [--frames N] [--size WxH] [--preset P] [--bframes N] [--qp N | --crf N] [--x264-threads N]
//                [--x264-params K=V:...] [--no-matplotlib] [--render-only] [--e2e-only] [--x264-sweep "SET;SET"]
// LP_NUM_THREADS (llvmpipe's rasteriser threads) is read from the environment.
#include <algorithm>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <string>
#include <vector>


#include "core/load.hpp"
#include "core/shape.hpp"
#include "render/animation.hpp"
#include "render/canvas.hpp"
#include "render/frame_sink.hpp"
#include "render/png_io.hpp"
#include "render/scene.hpp"
#include "render/yuv.hpp"

extern "C" {
#include <libavutil/pixfmt.h>
#include <libswscale/swscale.h>
#include <x264.h>
}

using namespace slidelink;
using namespace slidelink::render;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// Debian's interpreter, where python3-matplotlib installs (a pyenv python3 on PATH lacks it).
const char* kPython = "/usr/bin/python3";

double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// CPU time of this thread (CLOCK_THREAD_CPUTIME_ID) or of the whole process,
// all threads, llvmpipe's and x264's included (CLOCK_PROCESS_CPUTIME_ID). [ms]
double cpu_ms(clockid_t clock = CLOCK_PROCESS_CPUTIME_ID) {
  timespec t{};
  clock_gettime(clock, &t);
  return 1e3 * t.tv_sec + 1e-6 * t.tv_nsec;
}

// libx264 alone on the frames (yuv420p, one thread, no B-frames): the preset,
// then `set` ("key=value:..."). CPU time of the encoding thread, size, and
// x264's own PSNR. Returns false if x264 refuses the settings.
bool x264_alone(const std::vector<std::uint8_t>& yuv, int W, int H, int fps, long N, const std::string& preset,
                const std::string& set) {
  x264_param_t p;
  if (x264_param_default_preset(&p, preset.c_str(), nullptr) < 0) return false;
  p.i_width = W, p.i_height = H, p.i_csp = X264_CSP_I420, p.i_threads = 1, p.i_bframe = 0;
  p.i_fps_num = static_cast<std::uint32_t>(fps), p.i_fps_den = 1, p.b_vfr_input = 0, p.i_keyint_max = 2 * fps;
  p.b_repeat_headers = 0, p.analyse.b_psnr = 1;
  p.i_log_level = X264_LOG_INFO;  // PSNR is computed only at this level; the messages are dropped
  p.pf_log = [](void*, int, const char*, va_list) {};
  for (const auto& [key, value] : x264_param_pairs(set))
    if (x264_param_parse(&p, key.c_str(), value.c_str()) != 0) return false;
  x264_t* h = x264_encoder_open(&p);
  if (!h) return false;
  const std::size_t luma = static_cast<std::size_t>(W) * H, frame = luma * 3 / 2;
  x264_picture_t in, out;
  x264_picture_init(&in);
  in.img.i_csp = X264_CSP_I420, in.img.i_plane = 3;
  in.img.i_stride[0] = W, in.img.i_stride[1] = in.img.i_stride[2] = W / 2;
  x264_nal_t* nal = nullptr;
  int nn = 0;
  long bytes = 0, shown = 0;
  double psnr = 0;
  const double c0 = cpu_ms(CLOCK_THREAD_CPUTIME_ID);
  for (long k = 0; k <= N; ++k) {
    x264_picture_t* pic = nullptr;
    if (k < N) {
      std::uint8_t* y = const_cast<std::uint8_t*>(yuv.data()) + k * frame;
      in.img.plane[0] = y, in.img.plane[1] = y + luma, in.img.plane[2] = y + luma + luma / 4, in.i_pts = k;
      pic = &in;
    }
    do {
      const int n = x264_encoder_encode(h, &nal, &nn, pic, &out);
      if (n > 0) bytes += n, psnr += out.prop.f_psnr_avg, ++shown;
    } while (!pic && x264_encoder_delayed_frames(h) > 0);
  }
  const double cpu = cpu_ms(CLOCK_THREAD_CPUTIME_ID) - c0;
  x264_encoder_close(h);
  std::printf("  x264 alone [%s]%*s %6.2f ms/frame CPU  %5.2f KB/frame  %.2f dB\n", set.c_str(),
              std::max(0, 34 - static_cast<int>(set.size())), "", cpu / N, bytes / 1024.0 / N, shown ? psnr / shown : 0.0);
  return true;
}


// The matplotlib counterpart: the same frames (beam per element as lines, nodes,
// hub, tip trace, a text panel and a strip chart), Agg at the same pixel size.
const char* kMatplotlib = R"PY(
import json, sys, time
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.animation import FFMpegWriter
d = json.load(open(sys.argv[1])); mode = sys.argv[2]; out = sys.argv[3]
W, H = d["width"], d["height"]
fig = plt.figure(figsize=(W / 100, H / 100), dpi=100, facecolor="#16191f")
ax = fig.add_axes([0.26, 0, 0.74, 1]); ax.set_facecolor("#16191f"); ax.set_aspect("equal"); ax.axis("off")
ax.set_xlim(d["xlim"]); ax.set_ylim(d["ylim"])
sc = fig.add_axes([0.02, 0.2, 0.22, 0.25]); sc.set_xlim(0, d["duration"]); sc.set_ylim(d["tip_lo"], d["tip_hi"])
txt = fig.text(0.01, 0.98, "", color="w", va="top", family="DejaVu Sans", fontsize=10)
frames = d["frames"]
lines = [ax.plot([], [], lw=4, solid_capstyle="butt")[0] for _ in range(frames[0]["elements"] + 1)]
nodes, = ax.plot([], [], "o", color="#f2f2f2", ms=5)
hub, = ax.plot([], [], color="#c8ccd4", lw=2)
trace, = ax.plot([], [], color="#4fd1c5", alpha=0.45, lw=1)
strip, = sc.plot([], [], color="#4fd1c5")
def draw(k):
    f = frames[k]
    for i, ln in enumerate(lines):
        if i < len(f["parts"]):
            p = f["parts"][i]; ln.set_data(p["x"], p["y"]); ln.set_color(p["c"])
        else:
            ln.set_data([], [])
    nodes.set_data(f["nx"], f["ny"]); hub.set_data(f["hx"], f["hy"])
    trace.set_data(d["tipx"][:k + 1], d["tipy"][:k + 1])
    strip.set_data(d["t"][:k + 1], d["tipmm"][:k + 1])
    txt.set_text("%s\nt = %.3f s\nL = %.4f m\ntip = %+.3f mm\ntransition %s" %
                 (d["name"], d["t"][k], f["L"], d["tipmm"][k], f["tr"]))
t0 = time.perf_counter()
if mode == "mp4":
    w = FFMpegWriter(fps=d["fps"], codec="libx264", extra_args=["-preset", "superfast", "-pix_fmt", "yuv420p"])
    with w.saving(fig, out, dpi=100):
        for k in range(len(frames)):
            draw(k); w.grab_frame(facecolor=fig.get_facecolor())
else:
    for k in range(len(frames)):
        draw(k); fig.savefig("%s/f%05d.png" % (out, k), dpi=100, facecolor=fig.get_facecolor())
print("%.3f" % ((time.perf_counter() - t0) * 1e3 / len(frames)))
)PY";

// "a,b,c" lists built by appends (GCC 12 warns falsely, -Wrestrict, on chains of operator+).
void add(std::string& list, double v) {
  if (!list.empty()) list.push_back(',');
  list.append(std::to_string(v));
}

std::string hex(Rgba c) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", c.r, c.g, c.b);
  return b;
}

// Writes the frames' geometry (world coordinates, magnified) for the Python side.
void dump_frames(const RunRecord& run, const SceneRenderer& scene, int W, int H, int fps, const std::string& path) {
  const Model& m = run.model;
  const double K = scene.magnify();
  std::ofstream o(path);
  double xl = 1e300, xh = -1e300, yl = 1e300, yh = -1e300, tl = 1e300, th = -1e300;
  std::string frames, tipx, tipy, tt, tmm;
  for (std::size_t k = 0; k < run.frames.size(); ++k) {
    const FrameState& f = run.frames[k];
    std::string parts;
    for (int i = 0; i < m.beam.elements; ++i) {
      std::string xs, ys;
      for (int j = 0; j <= 16; ++j) {
        const Eigen::Vector2d p = global_point(m, f.kin, f.q, (i + j / 16.0) * m.element_length, K);
        add(xs, p.x());
        add(ys, p.y());
        xl = std::min(xl, p.x()), xh = std::max(xh, p.x()), yl = std::min(yl, p.y()), yh = std::max(yh, p.y());
      }
      const Rgba c = i == f.mesh.transition ? palette::transition
                     : i + 1 < f.mesh.first_active ? palette::frozen
                                                   : (i % 2 ? palette::free_b : palette::free_a);
      if (i) parts.push_back(',');
      parts += "{\"x\":[" + xs + "],\"y\":[" + ys + "],\"c\":\"" + hex(c) + "\"}";
    }
    std::string nx, ny;
    for (int j = 0; j <= m.beam.elements; ++j) {
      const Eigen::Vector2d p = global_point(m, f.kin, f.q, j * m.element_length, K);
      add(nx, p.x());
      add(ny, p.y());
    }
    const Eigen::Vector2d h0 = f.kin.o, h1 = f.kin.o + m.hub.length * f.kin.e1;
    const Eigen::Vector2d tip = global_point(m, f.kin, f.q, m.beam.length, K);
    const double mm = 1e3 * run.tip_deflection(k);
    tl = std::min(tl, mm), th = std::max(th, mm);
    add(tipx, tip.x());
    add(tipy, tip.y());
    add(tt, f.t);
    add(tmm, mm);
    if (k) frames.push_back(',');
    frames += "{\"elements\":" + std::to_string(m.beam.elements) + ",\"L\":" + std::to_string(f.kin.L.q) +
              ",\"tr\":\"" + std::to_string(f.mesh.transition + 1) + "\",\"parts\":[" + parts + "],\"nx\":[" + nx +
              "],\"ny\":[" + ny + "],\"hx\":[" + std::to_string(h0.x()) + "," + std::to_string(h1.x()) +
              "],\"hy\":[" + std::to_string(h0.y()) + "," + std::to_string(h1.y()) + "]}";
  }
  const double pad = 0.05 * std::max(xh - xl, yh - yl);
  o << "{\"name\":\"" << m.name << "\",\"width\":" << W << ",\"height\":" << H << ",\"fps\":" << fps
    << ",\"duration\":" << m.duration << ",\"xlim\":[" << xl - pad << "," << xh + pad << "],\"ylim\":[" << yl - pad
    << "," << yh + pad << "],\"tip_lo\":" << tl - 0.5 << ",\"tip_hi\":" << th + 0.5 << ",\"tipx\":[" << tipx
    << "],\"tipy\":[" << tipy << "],\"t\":[" << tt << "],\"tipmm\":[" << tmm << "],\"frames\":[" << frames << "]}";
}

// The script's own ms/frame (its loop alone); *whole_ms: the process's wall
// time, interpreter start-up, imports and reading the frames included.
double run_python(const std::string& script, const std::string& data, const std::string& mode, const std::string& out,
                  double* whole_ms) {
  const std::string cmd = std::string(kPython) + " " + script + " " + data + " " + mode + " " + out + " 2>/dev/null";
  const auto t0 = Clock::now();
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[64] = {};
  const bool got = std::fgets(buf, sizeof buf, p) != nullptr;
  const int rc = pclose(p);
  *whole_ms = ms(t0, Clock::now());
  return got && rc == 0 ? std::atof(buf) : -1;
}

// Wall time of `slidelink render CASE ARGS` (the whole process: start-up,
// simulation, drawing, encoding), the median of `runs`; -1 if it failed.
double run_cli(const std::string& args, int runs) {
  const std::string cmd = std::string(SLIDELINK_CLI) + " render " + args + " -q >/dev/null 2>&1";
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = Clock::now();
    if (std::system(cmd.c_str()) != 0) return -1;
    t.push_back(ms(t0, Clock::now()));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string case_path = std::string(SLIDELINK_SOURCE_DIR) + "/cases/fig07_deploy_rotate.json";
  int W = 1280, H = 720, fps = 30;
  long max_frames = -1;
  bool mpl = true, render_only = false, e2e_only = false;
  std::string sweep;  // --x264-sweep
  std::string preset = "superfast";
  Mp4Options mp4;
  std::string x264_params;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) max_frames = std::atol(argv[++i]);
    else if (a == "--size" && i + 1 < argc) std::sscanf(argv[++i], "%dx%d", &W, &H);
    else if (a == "--preset" && i + 1 < argc) preset = argv[++i];
    else if (a == "--x264-threads" && i + 1 < argc) mp4.threads = std::atoi(argv[++i]);
    else if (a == "--bframes" && i + 1 < argc) mp4.bframes = std::atoi(argv[++i]);
    else if (a == "--qp" && i + 1 < argc) mp4.qp = std::atoi(argv[++i]);
    else if (a == "--crf" && i + 1 < argc) mp4.crf = std::atoi(argv[++i]);
    else if (a == "--x264-params" && i + 1 < argc) x264_params = argv[++i];
    else if (a == "--no-matplotlib") mpl = false;
    else if (a == "--render-only") render_only = true;  // the first stage alone (perf record)
    else if (a == "--e2e-only") e2e_only = true, mpl = false;  // the two pipelines alone (settings compared)
    else if (a == "--x264-sweep" && i + 1 < argc) sweep = argv[++i];  // "SET;SET;...", then stop
    else if (a[0] != '-') case_path = a;
    else {
      std::fprintf(stderr, "usage: render_bench [CASE.json] [--frames N] [--size WxH] [--preset P] [--bframes N] [--qp N | --crf N] [--x264-threads N] "
                           "[--x264-params K=V:...] [--no-matplotlib] [--render-only] [--e2e-only] [--x264-sweep \"K=V:...;K=V:...\"]\n");
      return 2;
    }
  }
  const Model m = [&] {
    try {
      return load_case(case_path);
    } catch (const LoadError& e) {
      std::fprintf(stderr, "render_bench: %s\n", e.what());
      std::exit(2);
    }
  }();
  const fs::path tmp = fs::temp_directory_path() / ("slidelink_bench_" + std::to_string(::getpid()));
  fs::create_directories(tmp);

  auto t0 = Clock::now();
  RunRecord run = record_run(m, 1.0 / fps);
  const double sim_ms = ms(t0, Clock::now());
  if (!run.ok) {
    std::fprintf(stderr, "render_bench: numerical failure: %s\n", run.failure.c_str());
    return 3;
  }
  if (max_frames > 0 && static_cast<long>(run.frames.size()) > max_frames) run.frames.resize(max_frames);
  const long N = static_cast<long>(run.frames.size());
  mp4.preset = preset;
  const char* lp = std::getenv("LP_NUM_THREADS");
  std::printf("render_bench: %s, %ld frames %dx%d @ %d fps, %d elements; %u cores, LP_NUM_THREADS=%s, x264 threads %d (0: automatic), B-frames %d (-1: the preset's), %s %d%s%s\n",
              m.name.c_str(), N, W, H, fps, m.beam.elements, std::thread::hardware_concurrency(), lp ? lp : "(unset)",
              mp4.threads, mp4.bframes, mp4.crf >= 0 ? "crf" : "qp", mp4.crf >= 0 ? mp4.crf : mp4.qp, x264_params.empty() ? "" : ", x264-params ", x264_params.c_str());
  std::printf("  %-44s %8.2f ms total (%.3f ms/frame)\n", "simulate (dense output at frame times)", sim_ms, sim_ms / N);

  // 1. Scene + overlay, kept in memory for the later stages.
  if (!e2e_only) {
  Canvas canvas(W, H, font_px_for(H));
  SceneOptions so;
  // Frames are drawn into one reused buffer (as the pipeline's pool does) and
  // copied out untimed: first-touch page faults cost ~20 ms per 3.7 MB here.
  const SceneRenderer scene(run, W, H, so);
  std::vector<Image> frames(static_cast<std::size_t>(N), Image(W, H));
  Image work;
  double render_ms = 0, build_ms = 0, submit_ms = 0, raster_ms = 0, copy_ms = 0;
  const CanvasTimings c0 = canvas.timings();
  for (long k = 0; k < N; ++k) {
    t0 = Clock::now();
    scene.draw(canvas, static_cast<std::size_t>(k), work);
    render_ms += ms(t0, Clock::now());
    const CanvasTimings& ct = canvas.timings();
    build_ms += ct.build_ms, submit_ms += ct.submit_ms, raster_ms += ct.raster_ms, copy_ms += ct.copy_ms;
    frames[k].rgba = work.rgba;
  }
  render_ms /= N;
  const CanvasTimings& c1 = canvas.timings();
  std::printf("  %-44s %8.2f ms/frame\n", "scene + overlay (OSMesa llvmpipe, readback)", render_ms);
  std::printf("  %-44s %8.2f ms/frame\n", "  draw lists (scene, ImGui layout, Render)", build_ms / N);
  std::printf("  %-44s %8.2f ms/frame\n", "  GL calls (upload, llvmpipe binning)", submit_ms / N);
  std::printf("  %-44s %8.2f ms/frame\n", "  readback (rasterise, glReadPixels)", (raster_ms + copy_ms) / N);
  std::printf("  %-44s %5ld hit %ld drawn %ld unsafe\n", "  overlay's static layer", c1.cache_hits - c0.cache_hits,
              c1.cache_misses - c0.cache_misses, c1.cache_unsafe - c0.cache_unsafe);
  Image tmpimg;
  SceneOptions bare;
  bare.overlay = false;
  const SceneRenderer scene_bare(run, W, H, bare);
  t0 = Clock::now();
  double bare_submit = 0, bare_raster = 0;
  for (long k = 0; k < N; ++k) {
    scene_bare.draw(canvas, static_cast<std::size_t>(k), tmpimg);
    bare_submit += canvas.timings().submit_ms, bare_raster += canvas.timings().raster_ms;
  }
  std::printf("  %-44s %8.2f ms/frame  (GL calls %.2f, readback %.2f)\n", "  of which scene only (--no-overlay)",
              ms(t0, Clock::now()) / N, bare_submit / N, bare_raster / N);

  if (render_only) return 0;
  if (!sweep.empty()) {  // x264's settings compared on these frames (docs/log/rendering-passes.md, "Third pass")
    std::vector<std::uint8_t> yuv(static_cast<std::size_t>(W) * H * 3 / 2 * N);
    for (long k = 0; k < N; ++k) {
      std::uint8_t* y = yuv.data() + static_cast<std::size_t>(W) * H * 3 / 2 * k;
      rgba_to_yuv420p_bt709(frames[k].rgba.data(), W, H, y, W, y + W * H, W / 2, y + W * H * 5 / 4, W / 2);
    }
    for (std::size_t at = 0; at <= sweep.size();) {
      const std::size_t end = std::min(sweep.find(';', at), sweep.size());
      const std::string set = sweep.substr(at, end - at);
      if (!x264_alone(yuv, W, H, fps, N, preset, set)) std::printf("  x264 alone [%s]: refused\n", set.c_str());
      at = end + 1;
    }
    return 0;
  }
  // 2. RGBA -> yuv420p alone (the conversion inside the MP4 sink).
  {
    std::vector<std::uint8_t> yuv(static_cast<std::size_t>(W) * H * 3 / 2);  // planar Y, U, V
    std::uint8_t* py = yuv.data();
    std::uint8_t* pu = py + static_cast<std::size_t>(W) * H;
    std::uint8_t* pv = pu + static_cast<std::size_t>(W) * H / 4;
    t0 = Clock::now();
    for (long k = 0; k < N; ++k) rgba_to_yuv420p_bt709(frames[k].rgba.data(), W, H, py, W, pu, W / 2, pv, W / 2);
    std::printf("  %-44s %8.2f ms/frame\n", "RGBA -> yuv420p BT.709 (fixed point)", ms(t0, Clock::now()) / N);
    // libswscale, set to the same matrix and ranges, for comparison (item 4 of issue 19).
    std::vector<std::uint8_t> ref(yuv.size());
    SwsContext* sws = sws_getContext(W, H, AV_PIX_FMT_RGBA, W, H, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr,
                                     nullptr);
    if (sws) {
      const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
      sws_setColorspaceDetails(sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);  // full-range RGB in, limited YUV out
      std::uint8_t* dst[4] = {ref.data(), ref.data() + static_cast<std::size_t>(W) * H,
                              ref.data() + static_cast<std::size_t>(W) * H * 5 / 4, nullptr};
      const int dst_stride[4] = {W, W / 2, W / 2, 0};
      t0 = Clock::now();
      for (long k = 0; k < N; ++k) {
        const std::uint8_t* src[4] = {frames[k].rgba.data(), nullptr, nullptr, nullptr};
        const int src_stride[4] = {4 * W, 0, 0, 0};
        sws_scale(sws, src, src_stride, 0, H, dst, dst_stride);
      }
      const double sws_ms = ms(t0, Clock::now()) / N;
      rgba_to_yuv420p_bt709(frames[N - 1].rgba.data(), W, H, py, W, pu, W / 2, pv, W / 2);
      int maxd = 0;
      long differ = 0;
      for (std::size_t i = 0; i < yuv.size(); ++i) {
        const int d = std::abs(int(yuv[i]) - int(ref[i]));
        maxd = std::max(maxd, d), differ += d != 0;
      }
      std::printf("  %-44s %8.2f ms/frame  (%.1f%% of samples differ, by <= %d)\n",
                  "RGBA -> yuv420p BT.709 (libswscale)", sws_ms, 100.0 * differ / yuv.size(), maxd);
      sws_freeContext(sws);
    }
  }
  // 3. MP4 sink alone: conversion + x264 + mux.
  {
    auto sink = make_mp4_sink((tmp / "enc.mp4").string(), mp4, x264_params);
    t0 = Clock::now();
    sink->open(W, H, fps);
    for (const Image& f : frames) sink->write(f);
    sink->finish();
    const double t_ms = ms(t0, Clock::now()) / N;
    std::error_code size_ec;
    const auto bytes = fs::file_size(tmp / "enc.mp4", size_ec);
    std::printf("  %-44s %8.2f ms/frame  (%.1f KB/frame)\n", ("MP4 write (convert + x264 " + preset + " + mux)").c_str(),
                t_ms, size_ec ? 0.0 : bytes / 1024.0 / N);
  }
  // 4. PNG frames alone: encoding in memory, then the files.
  {
    t0 = Clock::now();
    std::size_t bytes = 0;
    for (const Image& f : frames) bytes += encode_png(f).size();
    std::printf("  %-44s %8.2f ms/frame  (%.0f KB/frame)\n", "PNG encode in memory", ms(t0, Clock::now()) / N,
                bytes / 1024.0 / N);
  }
  {
    PngSequenceSink sink((tmp / "png").string());
    t0 = Clock::now();
    sink.open(W, H, fps);
    for (const Image& f : frames) sink.write(f);
    sink.finish();
    std::printf("  %-44s %8.2f ms/frame\n", "PNG write (encode + files)", ms(t0, Clock::now()) / N);
  }
  }  // !e2e_only
  // 5. End to end: render and encode overlapped in two threads.
  double e2e_mp4 = 0, e2e_png = 0;
  {
    auto sink = make_mp4_sink((tmp / "e2e.mp4").string(), mp4, x264_params);
    AnimationOptions ao;
    ao.width = W, ao.height = H, ao.fps = fps;
    t0 = Clock::now();
    const double cpu0 = cpu_ms();
    const AnimationStats st = render_animation(run, ao, *sink);
    e2e_mp4 = ms(t0, Clock::now()) / N;
    std::printf("  %-44s %8.2f ms/frame  (render %.2f, write %.2f in parallel)\n", "END TO END -> MP4 (2 threads)",
                e2e_mp4, st.render_ms, st.write_ms);
    std::printf("  %-44s %8.2f ms/frame\n", "  CPU of the process per frame (both stages)", (cpu_ms() - cpu0) / N);
  }
  {
    PngSequenceSink sink((tmp / "e2e_png").string());
    AnimationOptions ao;
    ao.width = W, ao.height = H, ao.fps = fps;
    t0 = Clock::now();
    const double cpu0 = cpu_ms();
    render_animation(run, ao, sink);
    e2e_png = ms(t0, Clock::now()) / N;
    std::printf("  %-44s %8.2f ms/frame\n", "END TO END -> PNG frames (2 threads)", e2e_png);
    std::printf("  %-44s %8.2f ms/frame\n", "  CPU of the process per frame (both stages)",
                (cpu_ms() - cpu0) / N);
  }
  // 6. matplotlib, same frames, same machine, same run.
  if (mpl) {
    if (std::system((std::string(kPython) + " -c 'import matplotlib' >/dev/null 2>&1").c_str()) != 0) {
      std::printf("  matplotlib: skipped (python3-matplotlib not installed: apt-get install python3-matplotlib)\n");
    } else {
      const std::string script = (tmp / "mpl.py").string(), data = (tmp / "frames.json").string();
      std::ofstream(script) << kMatplotlib;
      const SceneRenderer scene(run, W, H, SceneOptions{});  // its magnification
      dump_frames(run, scene, W, H, fps, data);
      fs::create_directories(tmp / "mpl_png");
      const bool have_ffmpeg = std::system("command -v ffmpeg >/dev/null 2>&1") == 0;
      double mpl_mp4_whole = -1, mpl_png_whole = -1;
      const double mpl_mp4 =
          have_ffmpeg ? run_python(script, data, "mp4", (tmp / "mpl.mp4").string(), &mpl_mp4_whole) : -1;
      const double mpl_png = run_python(script, data, "png", (tmp / "mpl_png").string(), &mpl_png_whole);
      if (mpl_mp4 > 0)
        std::printf("  %-44s %8.2f ms/frame  -> slidelink is %.1fx faster\n", "matplotlib Agg + FFMpegWriter -> MP4",
                    mpl_mp4, mpl_mp4 / e2e_mp4);
      else
        std::printf("  matplotlib MP4: skipped (%s)\n", have_ffmpeg ? "script failed" : "no ffmpeg binary: apt-get install ffmpeg");
      if (mpl_png > 0)
        std::printf("  %-44s %8.2f ms/frame  -> slidelink is %.1fx faster\n", "matplotlib Agg savefig -> PNG frames",
                    mpl_png, mpl_png / e2e_png);
      else
        std::printf("  matplotlib PNG: skipped (script failed)\n");
      // 7. Whole processes, as a user runs them: `slidelink render` of the
      // case against the matplotlib script (which reads precomputed frames).
      if (max_frames < 0 && fs::exists(SLIDELINK_CLI)) {
        char size[32];
        std::snprintf(size, sizeof size, "%dx%d", W, H);
        const std::string common = case_path + " --size " + size + " --fps " + std::to_string(fps) + " ";
        const std::string rc = mp4.crf >= 0 ? " --crf " + std::to_string(mp4.crf) : " --qp " + std::to_string(mp4.qp);
        const double cli_mp4 = run_cli(common + "--preset " + preset + " --bframes " + std::to_string(mp4.bframes) + rc +
                                           " --mp4 " + (tmp / "cli.mp4").string(), 3);
        fs::create_directories(tmp / "cli_png");
        const double cli_png = run_cli(common + "--png-dir " + (tmp / "cli_png").string(), 3);
        const auto line = [&](const char* what, double cli, double whole, double loop) {
          if (cli <= 0 || loop <= 0) return;
          std::printf("  %-44s %8.0f ms (%.2f ms/frame); matplotlib %.0f ms -> %.1fx, its loop alone %.0f ms -> %.1fx\n",
                      what, cli, cli / N, whole, whole / cli, loop * N, loop * N / cli);
        };
        line("WHOLE PROCESS slidelink render -> MP4", cli_mp4, mpl_mp4_whole, mpl_mp4);
        line("WHOLE PROCESS slidelink render -> PNG", cli_png, mpl_png_whole, mpl_png);
      }
    }
  }
  std::printf("  targets (issue 19, 1280x720): end to end MP4 <= 6 ms/frame: %s; PNG frames <= 6 ms/frame: %s\n",
              e2e_mp4 <= 6.0 ? "met" : "NOT met", e2e_png <= 6.0 ? "met" : "NOT met");
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return 0;
}
