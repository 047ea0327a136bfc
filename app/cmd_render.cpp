// render, plot, contact-sheet: pictures of runs (render/ library). Built as
// the module libslidelink_draw.so, which the executable opens only when one of
// these commands runs (app/cmd_draw.cpp): OSMesa, LLVM and x264 stay out of
// every other command's process (issue 13).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/draw_args.hpp"
#include "app/progress.hpp"
#include "app/serve_args.hpp"
#include "core/atomic_file.hpp"
#include "core/load.hpp"
#include "core/simulate.hpp"
#include "render/animation.hpp"
#include "render/contact_sheet.hpp"
#include "render/frame_sink.hpp"
#include "render/plot.hpp"
#include "render/png_io.hpp"
#include "serve/server.hpp"
#ifdef SLIDELINK_HAVE_SUNDIALS
#include "sundials/cvode_integrator.hpp"
#endif

namespace slidelink::app {

namespace {

using namespace slidelink::render;

// "1280x720" -> (1280, 720); false on bad syntax or a size out of [16, 8192].
bool parse_size(const std::string& s, int& w, int& h) {
  int n = 0;
  if (std::sscanf(s.c_str(), "%dx%d%n", &w, &h, &n) != 2 || n != static_cast<int>(s.size())) return false;
  return w >= 16 && h >= 16 && w <= 8192 && h <= 8192;
}

int fail(const char* cmd, const std::string& msg, int code) {
  std::fprintf(stderr, "%s: error: %s\n", cmd, msg.c_str());
  return code;
}

// Every frame's state is kept until the run is drawn: the count is checked
// before anything is allocated.
bool frames_fit(const char* cmd, const Model& m, int fps, int& code) {
  const double frames = std::floor(m.duration * fps) + 1;
  if (frames <= 1e6) return true;
  code = fail(cmd, "duration: " + std::to_string(m.duration) + " s at " + std::to_string(fps) + " fps gives " +
                       std::to_string(static_cast<long long>(frames)) + " frames, more than the limit of 1e6",
              bad_input);
  return false;
}

// A case the scene can draw at fps frames per second, or nothing (code set).
std::optional<Model> load_drawable(const char* cmd, const std::string& path, const std::vector<std::string>& sets,
                                   int fps, int& code) {
  std::optional<Model> m = load(cmd, path, sets, code);
  if (!m) return m;
  if (m->beam.discretisation == Discretisation::spectral) {  // the scene draws the FE mesh's nodes and elements
    code = fail(cmd, "beam.discretisation: spectral runs are not drawn (plot and run take them)", bad_input);
    return std::nullopt;
  }
  if (!frames_fit(cmd, *m, fps, code)) return std::nullopt;
  return m;
}

int cmd_render(const RenderArgs& a) {
  const char* cmd = "slidelink render";
  int w = 0, h = 0;
  if (!parse_size(a.size, w, h)) return fail(cmd, "--size '" + a.size + "': expected WxH, 16..8192", bad_input);
  if (!a.mp4.empty() && (w % 2 || h % 2))
    return fail(cmd, "--size " + a.size + ": MP4 (yuv420p) needs even width and height", bad_input);
  if (a.fps < 1 || a.fps > 240) return fail(cmd, "--fps must be in [1, 240]", bad_input);
  if (a.magnify < 0.0 || !std::isfinite(a.magnify)) return fail(cmd, "--magnify must be positive", bad_input);
  if (a.mp4.empty() && a.png_dir.empty()) return fail(cmd, "give --mp4 FILE and/or --png-dir DIR", bad_input);
  int code = ok;
  const std::optional<Model> loaded = load_drawable(cmd, a.case_path, a.sets, a.fps, code);
  if (!loaded) return code;
  const Model& m = *loaded;
  try {
    // Made before the (possibly long) simulation: a missing libx264 fails fast.
    TeeSink sink;
    Mp4Options mp4;
    mp4.preset = a.preset, mp4.crf = a.crf, mp4.qp = a.qp, mp4.bframes = a.bframes;
    if (!a.mp4.empty()) sink.add(make_mp4_sink(a.mp4, mp4));
    if (!a.png_dir.empty()) sink.add(std::make_unique<PngSequenceSink>(a.png_dir));
    const double frames = std::floor(m.duration * a.fps + 1e-9) + 1;
    Progress sim("render (simulating)", "frames", frames, a.quiet);
    const RunRecord run = record_run(m, 1.0 / a.fps, [&](std::size_t k) { sim.update(static_cast<double>(k)); });
    sim.finish();
    if (!run.ok)
      return fail(cmd, "numerical failure: " + run.failure + " (no output written)", numerical_failure);
    AnimationOptions opt;
    opt.width = w, opt.height = h, opt.fps = a.fps;
    opt.scene.magnify = a.magnify;
    opt.scene.overlay = !a.no_overlay;
    opt.scene.trace = !a.no_trace;
    Progress bar("render", "frames", static_cast<double>(run.frames.size()), a.quiet);
    opt.on_frame = [&](long done, long) { bar.update(static_cast<double>(done)); };
    const AnimationStats st = render_animation(run, opt, sink);
    bar.finish();
    if (!a.quiet)
      std::fprintf(stderr, "%s: %ld frames %dx%d @ %d fps, deflection x%g -> %s%s%s  (%.2f ms/frame)\n",
                   m.name.c_str(), st.frames, w, h, a.fps, st.magnify, a.mp4.c_str(),
                   a.mp4.empty() || a.png_dir.empty() ? "" : " + ", a.png_dir.c_str(), st.wall_ms);
  } catch (const RenderError& e) {
    return fail(cmd, e.what(), io_error);
  }
  return ok;
}


int cmd_sheet(const SheetArgs& a) {
  const char* cmd = "slidelink contact-sheet";
  ContactSheetOptions o;
  if (!parse_size(a.tile, o.tile_width, o.tile_height))
    return fail(cmd, "--tile '" + a.tile + "': expected WxH, 16..8192", bad_input);
  if (a.frames < 1 || a.frames > 400) return fail(cmd, "--frames must be in [1, 400]", bad_input);
  if (a.columns < 1 || a.columns > 64) return fail(cmd, "--columns must be in [1, 64]", bad_input);
  if (a.magnify < 0.0 || !std::isfinite(a.magnify)) return fail(cmd, "--magnify must be positive", bad_input);
  o.frames = a.frames, o.columns = a.columns, o.magnify = a.magnify;
  int code = ok;
  const std::optional<Model> loaded = load_drawable(cmd, a.case_path, a.sets, a.fps, code);
  if (!loaded) return code;
  const Model& m = *loaded;
  try {
    const RunRecord run = record_run(m, 1.0 / a.fps);
    if (!run.ok) return fail(cmd, "numerical failure: " + run.failure + " (no output written)", numerical_failure);
    write_png(a.png, render_contact_sheet(run, o));
  } catch (const RenderError& e) {
    return fail(cmd, e.what(), io_error);
  }
  return ok;
}


// One series: a case file with its own overrides and optional label.
struct SeriesSpec {
  std::string path, label;
  std::vector<std::string> sets;
};

// The series list from the plot's free arguments, in order:
// `CASE [--set K=V]... [--label TEXT]`; a --set before the first CASE applies to all.
bool parse_series(const std::vector<std::string>& args, std::vector<SeriesSpec>& out, std::string& err) {
  std::vector<std::string> common;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& t = args[i];
    std::string key, value;
    bool has_value = false;
    if (t.rfind("--", 0) == 0) {
      const auto eq = t.find('=');
      key = t.substr(0, eq);
      if (eq != std::string::npos) value = t.substr(eq + 1), has_value = true;
      if (key != "--set" && key != "--label") return err = "unknown option " + key, false;
      if (!has_value) {
        if (i + 1 >= args.size()) return err = key + " needs a value", false;
        value = args[++i];
      }
      if (key == "--set") {
        (out.empty() ? common : out.back().sets).push_back(value);
      } else {
        if (out.empty()) return err = "--label must follow its CASE", false;
        out.back().label = value;
      }
    } else {
      out.push_back(SeriesSpec{t, "", common});
    }
  }
  if (out.empty()) return err = "give at least one CASE", false;
  return true;
}

// What plot --y draws: its axis label and its value at a sample.
struct PlotQuantity {
  const char* name;
  const char* label;
  double (*value)(const Sample&);
};
constexpr PlotQuantity kPlotQuantities[] = {
    {"tip_deflection", "tip deflection [mm]", [](const Sample& s) { return 1e3 * s.tip_deflection; }},
    {"torque1", "torque1 [N m]", [](const Sample& s) { return s.joints.torque1; }},
    {"torque2", "torque2 [N m]", [](const Sample& s) { return s.joints.torque2; }},
    {"slide_force", "slide force [N]", [](const Sample& s) { return s.joints.slide_force; }},
    {"energy", "energy of the system [J]", [](const Sample& s) { return s.energy; }},
    {"joint_work", "work of the joints [J]", [](const Sample& s) { return s.joint_work; }},
    {"elastic_energy", "elastic energy [J]", [](const Sample& s) { return s.elastic_energy; }},
};

int cmd_plot(const PlotArgs& a, const std::vector<std::string>& extras) {
  const char* cmd = "slidelink plot";
  PlotOptions po;
  if (!parse_size(a.size, po.width, po.height)) return fail(cmd, "--size '" + a.size + "': expected WxH", bad_input);
  if (a.png.empty()) return fail(cmd, "--png FILE is required", bad_input);
  const PlotQuantity* quantity = nullptr;
  for (const PlotQuantity& q : kPlotQuantities)
    if (a.y == q.name) quantity = &q;
  if (!quantity) return fail(cmd, "--y '" + a.y + "': not a plotted quantity", bad_input);
  po.y_label = quantity->label;
  std::vector<SeriesSpec> specs;
  std::string err;
  if (!parse_series(extras, specs, err)) return fail(cmd, err, bad_input);
  std::vector<Model> models;
  int code = ok;
  for (const SeriesSpec& spec : specs) {
    std::optional<Model> m = load(cmd, spec.path, spec.sets, code);
    if (!m) return code;
    models.push_back(std::move(*m));
  }
  std::vector<PlotSeries> series;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const Model& m = models[i];
    PlotSeries s;
    s.label = specs[i].label;
    if (s.label.empty()) {
      s.label = m.name;
      for (std::size_t k = 0; k < specs[i].sets.size(); ++k)
        s.label += (k == 0 ? "  " : ", ") + specs[i].sets[k];
    }
    const RunResult r = simulate(m, m.output_interval, [&](const Sample& smp) {
      s.x.push_back(smp.t);
      s.y.push_back(quantity->value(smp));
    });
    if (!r.ok) return fail(cmd, m.name + ": numerical failure: " + r.failure + " (no plot written)", numerical_failure);
    series.push_back(std::move(s));
  }
  po.title = !a.title.empty() ? a.title : !models[0].description.empty() ? models[0].description : models[0].name;
  try {
    Image img;
    render_plot(series, po, img);
    write_png(a.png, img);
  } catch (const RenderError& e) {
    return fail(cmd, e.what(), io_error);
  }
  return ok;
}

}  // namespace

namespace {

// The module has its own copy of core and its own libstdc++ (app/CMakeLists.txt):
// so it registers CVODE with its own integrator registry, hands the signals to
// its own temporaries' slots (the executable has none while a drawing command
// runs), and lets no exception out, answering as run_cli does.
template <class F>
int entry(F&& f) {
  remove_temporaries_on_signal();
#ifdef SLIDELINK_HAVE_SUNDIALS
  register_sundials_integrators();
#endif
  try {
    return f();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "slidelink: error: out of memory (nothing written)\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slidelink: error: %s (nothing written)\n", e.what());
  }
  return io_error;
}

}  // namespace

int cmd_figures(const FiguresArgs& a);  // app/cmd_figures.cpp

// The module's entry points, looked up by name from app/cmd_draw.cpp.
extern "C" int slidelink_draw_render(const RenderArgs* a) {
  return entry([&] { return cmd_render(*a); });
}
extern "C" int slidelink_draw_serve(const ServeArgs* a) {  // app/cmd_serve.cpp
  return entry([&] { return serve::serve_main(*a); });
}
extern "C" int slidelink_draw_sheet(const SheetArgs* a) {
  return entry([&] { return cmd_sheet(*a); });
}
extern "C" int slidelink_draw_plot(const PlotArgs* a, const std::vector<std::string>* extras) {
  return entry([&] { return cmd_plot(*a, *extras); });
}

extern "C" int slidelink_draw_figures(const FiguresArgs* a) {
  return entry([&] { return cmd_figures(*a); });
}

}  // namespace slidelink::app
