// The drawing commands' command lines, and the module that runs them: the
// render stack (OSMesa, LLVM, x264) is opened with dlopen only when a
// drawing command runs, so run, info, converge, estimate and --help start
// without it (issue 13; docs/performance-notes.md).
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <memory>
#include <string>

#include "app/commands.hpp"
#include "app/draw_args.hpp"

namespace slidelink::app {

namespace {

// libslidelink_draw.so beside the executable, opened once.
void* draw_module(const char* cmd) {
  static void* handle = nullptr;
  if (handle) return handle;
  char exe[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  std::string dir = n > 0 ? std::string(exe, static_cast<size_t>(n)) : std::string(".");
  dir = dir.substr(0, dir.find_last_of('/') == std::string::npos ? 0 : dir.find_last_of('/'));
  const std::string path = (dir.empty() ? "." : dir) + "/libslidelink_draw.so";
  handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle)
    std::fprintf(stderr,
                 "%s: error: the render stack is not available (%s); it needs libosmesa6, libpng16-16, "
                 "libdeflate0 and, for MP4, libx264-164 (tools/setup.sh installs them)\n",
                 cmd, ::dlerror());
  return handle;
}

template <class F>
F* entry(const char* cmd, const char* name) {
  void* h = draw_module(cmd);
  if (!h) return nullptr;
  void* f = ::dlsym(h, name);
  if (!f) std::fprintf(stderr, "%s: error: %s not found in the render module (%s)\n", cmd, name, ::dlerror());
  return reinterpret_cast<F*>(f);
}

}  // namespace

void* draw_entry(const char* cmd, const char* name) { return entry<void>(cmd, name); }

void register_render_commands(CLI::App& app, int& exit_code) {
  auto r = std::make_shared<RenderArgs>();
  CLI::App* rc = app.add_subcommand("render", "render a case's animation to MP4 and/or PNG frames (headless)");
  rc->add_option("case", r->case_path, "case file (JSON)")->required();
  rc->add_option("--mp4", r->mp4, "H.264 MP4 output file");
  rc->add_option("--png-dir", r->png_dir, "directory for PNG frames frame_000000.png ...");
  rc->add_option("--fps", r->fps, "frames per second (frame spacing 1/fps of simulated time)")->capture_default_str();
  rc->add_option("--size", r->size, "frame size WxH")->capture_default_str();
  rc->add_option("--magnify", r->magnify, "deflection magnification (default: automatic)");
  rc->add_flag("--no-overlay", r->no_overlay, "scene only, no text panel");
  rc->add_flag("--no-trace", r->no_trace, "no tip path");
  rc->add_option("--preset", r->preset, "x264 preset")->capture_default_str();
  CLI::Option* qp = rc->add_option("--qp", r->qp, "x264 constant quantizer, 0-51 (lower is better and larger)")
                        ->capture_default_str()->check(CLI::Range(0, 51));
  rc->add_option("--crf", r->crf, "x264 constant rate factor, 0-51, in place of --qp (slower: docs/performance.md)")
      ->check(CLI::Range(0, 51))->excludes(qp);
  rc->add_option("--bframes", r->bframes, "x264 B-frames, -1: the preset's (superfast: 3); 0 is faster (docs/performance.md)")
      ->capture_default_str()->check(CLI::Range(-1, 16));
  rc->add_option("--set", r->sets, "override a scalar key: --set beam.elements=16");
  rc->add_flag("-q,--quiet", r->quiet, "no progress or summary on stderr");
  rc->callback([r, &exit_code] { auto* f = entry<int(const RenderArgs*)>("slidelink render", "slidelink_draw_render");
    exit_code = f ? f(r.get()) : io_error; });

  auto s = std::make_shared<SheetArgs>();
  CLI::App* sc = app.add_subcommand("contact-sheet", "a grid of frames of one run in one PNG");
  sc->add_option("case", s->case_path, "case file (JSON)")->required();
  sc->add_option("--png", s->png, "output PNG")->required();
  sc->add_option("--frames", s->frames, "number of tiles")->capture_default_str();
  sc->add_option("--columns", s->columns, "tiles per row")->capture_default_str();
  sc->add_option("--tile", s->tile, "tile size WxH")->capture_default_str();
  sc->add_option("--magnify", s->magnify, "deflection magnification (default: automatic)");
  sc->add_option("--set", s->sets, "override a scalar key");
  sc->callback([s, &exit_code] { auto* f = entry<int(const SheetArgs*)>("slidelink contact-sheet", "slidelink_draw_sheet");
    exit_code = f ? f(s.get()) : io_error; });

  auto p = std::make_shared<PlotArgs>();
  CLI::App* pc = app.add_subcommand(
      "plot", "tip deflection [mm] (or --y QUANTITY) against time for one or more cases, as PNG.\n"
              "Series: CASE [--set K=V]... [--label TEXT] ...; a --set before the first CASE applies to all.");
  pc->add_option("--png", p->png, "output PNG")->required();
  pc->add_option("--size", p->size, "image size WxH")->capture_default_str();
  pc->add_option("--title", p->title, "title (default: the first case's description)");
  pc->add_option("--y", p->y,
                 "quantity against time: tip_deflection, torque1, torque2, slide_force, energy, joint_work, "
                 "elastic_energy")
      ->capture_default_str();
  pc->allow_extras();  // the series list, parsed in order by parse_series
  pc->callback([p, pc, &exit_code] { auto* f = entry<int(const PlotArgs*, const std::vector<std::string>*)>("slidelink plot", "slidelink_draw_plot");
    const std::vector<std::string> extras = pc->remaining();
    exit_code = f ? f(p.get(), &extras) : io_error; });

  auto g = std::make_shared<FiguresArgs>();
  CLI::App* gc = app.add_subcommand(
      "figures", "the paper's figures 2-14 regenerated from cases/ (PNG, CSV) with an offline index.html");
  gc->add_option("--out", g->out, "output folder")->capture_default_str();
  gc->add_option("--only", g->only, "only these figures: --only 4,7,12");
  gc->add_option("--cases", g->cases, "folder of the case files (default: ./cases, else the source tree's)");
  gc->add_option("--jobs", g->jobs, "simulation threads (default: one per core)");
  gc->add_option("--modes", g->modes, "modes of the spectral reference")->capture_default_str();
  gc->add_flag("-q,--quiet", g->quiet, "no progress or summary on stderr");
  gc->callback([g, &exit_code] { auto* f = entry<int(const FiguresArgs*)>("slidelink figures", "slidelink_draw_figures");
    exit_code = f ? f(g.get()) : io_error; });
}

}  // namespace slidelink::app
