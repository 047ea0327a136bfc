// slidelink serve's frame costs: one served frame (ImGui controls + scene +
// overlay, rasterised) and its compression, JPEG (libturbojpeg, qualities
// and chroma subsampling) against PNG (zlib level 1, no filter), in ms per
// frame and KB, over the frames of a run. The numbers behind the choice of
// the frame codec (docs/serve.md).
//
//   serve_bench [CASE.json] [--frames N] [--size WxH]
#include <turbojpeg.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/load.hpp"
#include "render/canvas.hpp"
#include "render/png_io.hpp"
#include "render/scene.hpp"
#include "serve/panel.hpp"

using namespace slidelink;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = std::string(SLIDELINK_SOURCE_DIR) + "/cases/fig07_deploy_rotate.json";
  int frames = 60, w = 1280, h = 720;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (a == "--size" && i + 1 < argc) std::sscanf(argv[++i], "%dx%d", &w, &h);
    else path = a;
  }
  const Model m = load_case(path);
  const auto t_sim = Clock::now();
  auto rec = std::make_shared<render::RunRecord>(render::record_run(m, m.output_interval));
  const double sim_ms = ms_since(t_sim);
  render::Canvas canvas(w, h, render::font_px_for(h));
  render::SceneOptions so;
  so.reserve_right = serve::panel_width(w);
  render::SceneRenderer scene(*rec, w, h, so);
  serve::RunOutcome shown;
  shown.record = rec;
  serve::PanelState ps;
  ps.draft = *m.source;
  serve::PanelView pv;
  pv.shown = &shown;
  pv.width = w, pv.height = h;
  pv.scene_magnify = scene.magnify();

  struct Jpeg {
    int quality, samp;
    const char* name;
    std::vector<double> ms, kb;
  };
  std::vector<Jpeg> jpegs = {{75, TJSAMP_420, "jpeg q75 4:2:0", {}, {}}, {85, TJSAMP_420, "jpeg q85 4:2:0", {}, {}},
                             {95, TJSAMP_420, "jpeg q95 4:2:0", {}, {}}, {85, TJSAMP_444, "jpeg q85 4:4:4", {}, {}},
                             {95, TJSAMP_444, "jpeg q95 4:4:4", {}, {}}};
  std::vector<double> render_ms, png_ms, png_kb, tj_decode_ms;
  tjhandle tj = tjInitCompress(), td = tjInitDecompress();
  std::vector<unsigned char> rgb(static_cast<std::size_t>(w) * h * 4);
  render::Image img;
  serve::Layout layout;
  const std::size_t n = rec->frames.size();
  for (int f = 0; f < frames; ++f) {
    const std::size_t k = n * static_cast<std::size_t>(f) / static_cast<std::size_t>(frames);
    ps.t = rec->frames[k].t;
    const auto t0 = Clock::now();
    scene.begin_frame(canvas);
    serve::draw_panel(ps, pv, layout);
    scene.compose(canvas, k);
    canvas.end(img);
    render_ms.push_back(ms_since(t0));
    for (Jpeg& j : jpegs) {
      unsigned char* buf = nullptr;
      unsigned long size = 0;
      const auto t1 = Clock::now();
      tjCompress2(tj, img.rgba.data(), w, 0, h, TJPF_RGBX, &buf, &size, j.samp, j.quality, TJFLAG_FASTDCT);
      j.ms.push_back(ms_since(t1));
      j.kb.push_back(size / 1024.0);
      if (j.quality == 85 && j.samp == TJSAMP_420) {  // what a decoder pays for it (libjpeg-turbo, as Chromium's)
        const auto t2 = Clock::now();
        tjDecompress2(td, buf, size, rgb.data(), w, 0, h, TJPF_RGBX, TJFLAG_FASTDCT);
        tj_decode_ms.push_back(ms_since(t2));
      }
      tjFree(buf);
    }
    const auto t3 = Clock::now();
    const std::string png = render::encode_png(img);
    png_ms.push_back(ms_since(t3));
    png_kb.push_back(png.size() / 1024.0);
  }
  tjDestroy(tj);
  tjDestroy(td);
  std::printf("%s, %zu samples simulated in %.1f ms; %d frames at %dx%d (medians)\n", m.name.c_str(), n, sim_ms, frames, w,
              h);
  std::printf("  %-18s %8.2f ms/frame  (ImGui controls + scene + overlay, rasterised and read back)\n", "render",
              median(render_ms));
  for (const Jpeg& j : jpegs) std::printf("  %-18s %8.2f ms/frame %8.1f KB\n", j.name, median(j.ms), median(j.kb));
  std::printf("  %-18s %8.2f ms/frame %8.1f KB\n", "png (level 1)", median(png_ms), median(png_kb));
  std::printf("  %-18s %8.2f ms/frame\n", "jpeg q85 decode", median(tj_decode_ms));
  return 0;
}
