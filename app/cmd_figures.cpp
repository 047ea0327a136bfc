// figures: the paper's section 4 regenerated from cases/ in one command (issue
// 16): curve figures as PNG + CSV, the mechanism and configuration pictures by
// the scene renderer, the deploying-beam strip, and an offline index.html with
// captions, case files and the measured differences between the curves.
// In the render module (app/cmd_draw.cpp opens it). The simulations run on
// worker threads; drawing stays on this thread (one GL and ImGui context at a
// time), overlapping with them.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <ctime>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/commands.hpp"
#include "app/draw_args.hpp"
#include "app/progress.hpp"
#include "core/convergence.hpp"
#include "core/csv.hpp"
#include "core/load.hpp"
#include "core/simulate.hpp"
#include "render/contact_sheet.hpp"
#include "render/figure_scene.hpp"
#include "render/plot.hpp"
#include "render/png_io.hpp"
#include "render/run_record.hpp"
#include "render/scene.hpp"

#ifndef SLIDELINK_CASES_DIR
#define SLIDELINK_CASES_DIR "cases"
#endif

namespace slidelink::app {

namespace {

using namespace slidelink::render;
namespace fs = std::filesystem;

enum class Kind {
  reference,      // paper n = 4, converged reference, consistent n = 4
  end_mass,       // with / without the 2 kg end mass, paper and consistent
  mechanism,      // the arm in one position, its parts named
  configuration,  // start and end positions and the tip's path
  strip,          // the deploying beam at several times, transition element highlighted
};

struct FigureDef {
  int number;
  Kind kind;
  const char* caption;  // the paper's, with the scan's OCR errors cleaned
  const char* title;    // the plot's or picture's title
  const char* without;  // the case (without end mass for end_mass figures)
  const char* with;     // end_mass: the case with the 2 kg end mass
};

// Captions from Al-Bedoor & Khulief 1997, section 4. Fig. 7's second line key
// did not survive the scan; its caption says so rather than guess it.
constexpr FigureDef kFigures[] = {
    {2, Kind::mechanism, "Schematic diagram of a planar mechanism.",
     "Fig. 2: the planar mechanism (configuration 2 mid-way, t = 2 s)", "fig13_config2_forward_endmass", nullptr},
    {3, Kind::strip, "Extending beam at different points in time showing the transition element.",
     "Fig. 3: deploying beam", "fig04_deploy", nullptr},
    {4, Kind::reference, "Tip deflection of a deploying beam; v = 0.3 m/s. \u2014, AMM; \u2026, FEM.",
     "Fig. 4: deploying beam, v = 0.3 m/s", "fig04_deploy", nullptr},
    {5, Kind::reference, "As Figure 4 but for retracting beam.", "Fig. 5: retracting beam, v = -0.3 m/s",
     "fig05_retract", nullptr},
    {6, Kind::end_mass,
     "Tip deflection of a deploying beam; v = 0.3 m/s. \u2014, with 2 kg end mass; \u00b7\u00b7\u00b7, without end mass.",
     "Fig. 6: deploying beam, v = 0.3 m/s, with and without end mass", "fig04_deploy", "fig06_deploy_endmass"},
    {7, Kind::reference,
     "Tip deflection of a deploying and rotating beam; v = 0.3 m/s and \u03c9 = 0.1 rad/s. \u2014, FEM; "
     "(line key illegible in the scan), AMM.",
     "Fig. 7: deploying and rotating beam, v = 0.3 m/s, \u03c9 = 0.1 rad/s", "fig07_deploy_rotate", nullptr},
    {8, Kind::reference, "As Figure 7 but for retracting and rotating beam.",
     "Fig. 8: retracting and rotating beam, v = -0.3 m/s, \u03c9 = 0.1 rad/s", "fig08_retract_rotate", nullptr},
    {9, Kind::configuration, "Planar configuration 1.", "Fig. 9: configuration 1, P\u2080 to P\u2081",
     "fig10_config1_forward", nullptr},
    {10, Kind::end_mass,
     "Tip deflection while moving from P\u2080 to P\u2081. \u2014, with 2 kg end mass; \u2026, without end mass.",
     "Fig. 10: configuration 1, P\u2080 to P\u2081", "fig10_config1_forward", "fig10_config1_forward_endmass"},
    {11, Kind::end_mass, "As Figure 10 but moving from P\u2081 to P\u2080.",
     "Fig. 11: configuration 1, P\u2081 to P\u2080", "fig11_config1_reverse", "fig11_config1_reverse_endmass"},
    {12, Kind::configuration, "Planar configuration 2.", "Fig. 12: configuration 2, P\u2080 to P\u2082",
     "fig13_config2_forward", nullptr},
    {13, Kind::end_mass,
     "Tip deflection while moving from P\u2080 to P\u2082. \u2014, with 2 kg end mass; \u00b7\u00b7\u00b7, without end mass.",
     "Fig. 13: configuration 2, P\u2080 to P\u2082", "fig13_config2_forward", "fig13_config2_forward_endmass"},
    {14, Kind::end_mass, "As Figure 13 but moving from P\u2082 to P\u2080.",
     "Fig. 14: configuration 2, P\u2082 to P\u2080", "fig14_config2_reverse", "fig14_config2_reverse_endmass"},
};

// The runs behind the curves. The paper's curve is its formulation on its
// mesh (n = 4); the reference is the spectral Galerkin model, which shares no
// code with the FE model: 16 modes at the default rtol are within 1.0e-5 to
// 2.5e-5 of peak (RMS) of 40 modes at rtol 1e-9 on figs. 4, 5, 7, 8, over 100x
// below the smallest difference the figures show (docs/figures.md), at a
// twentieth of the cost.
const std::vector<std::string> kPaper = {"formulation=paper", "beam.elements=4"};
const std::vector<std::string> kConsistent = {"formulation=consistent", "beam.elements=4"};
std::vector<std::string> reference_sets(int modes) {
  return {"formulation=consistent", "beam.discretisation=spectral", "beam.modes=" + std::to_string(modes)};
}

constexpr int kPlotW = 900, kPlotH = 560;   // curve figures [px]
constexpr int kSceneW = 960, kSceneH = 540;  // pictures [px]
constexpr double kStripTimes[] = {0.0, 0.8, 1.6, 2.4, 3.2, 4.0};  // fig. 3 [s]: L = 1.8 ... 3.0 m

// One simulation: a tip trace (curves) or a recorded run (pictures).
struct Job {
  std::string case_name;
  std::vector<std::string> sets;
  double record_interval = 0.0;  // > 0: record the run for the scene at this spacing [s]
  double weight = 1.0;           // expected cost, for the order of the queue
  // Results, written by one worker, read once `done`.
  std::optional<Model> model;
  std::vector<double> t, tip_mm;
  std::optional<RunRecord> record;
  bool ok = true;
  std::string failure;
  double cpu_ms = 0.0, wall_ms = 0.0;
  bool done = false;
};

struct Series {
  std::string label, column;  // legend, CSV column
  Job* job;
  Rgba colour;
  float width;
  std::vector<std::string> sets;  // for the reproducing command
  const char* case_name;
};

struct Comparison {
  std::string what;
  ErrorMetrics e;
};

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string sci(double x, int digits = 2) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*e", digits, x);
  return b;
}

std::string fig_id(int n) {
  char b[16];
  std::snprintf(b, sizeof b, "fig%02d", n);
  return b;
}

// A case file: the --cases directory, else ./cases, else the source tree's.
std::string cases_dir(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  if (fs::is_directory("cases", ec) && fs::is_regular_file("cases/fig04_deploy.json", ec)) return "cases";
  return SLIDELINK_CASES_DIR;
}

// Runs the jobs on `threads` workers, longest first; wait(j) blocks until j is done.
class Runner {
 public:
  Runner(std::vector<Job*> jobs, int threads, Progress& bar, std::atomic<int>& finished)
      : jobs_(std::move(jobs)), bar_(bar), finished_(finished) {
    std::stable_sort(jobs_.begin(), jobs_.end(), [](const Job* a, const Job* b) { return a->weight > b->weight; });
    for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { work(); });
  }
  ~Runner() {
    for (std::thread& w : workers_) w.join();
  }
  void wait(const Job& j) {
    std::unique_lock lk(mu_);
    cv_.wait(lk, [&] { return j.done; });
  }

 private:
  void work() {
    for (std::size_t i; (i = next_.fetch_add(1)) < jobs_.size();) {
      Job& j = *jobs_[i];
      try {  // nothing may leave a thread (std::terminate): the failure goes to the figure
        run(j);
      } catch (const std::exception& e) {
        j.ok = false;
        j.failure = e.what();
      }
      {
        std::lock_guard lk(mu_);
        j.done = true;
      }
      cv_.notify_all();
      bar_.update(++finished_);
    }
  }
  static void run(Job& j) {
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    const Model& m = *j.model;
    if (j.record_interval > 0) {
      j.record.emplace(record_run(m, j.record_interval));
      j.ok = j.record->ok;
      j.failure = j.record->failure;
    } else {
      const std::size_t rows = static_cast<std::size_t>(std::floor(m.duration / m.output_interval + 1e-9)) + 1;
      j.t.reserve(rows);
      j.tip_mm.reserve(rows);
      const RunResult r = simulate(m, m.output_interval, [&](const Sample& s) {
        j.t.push_back(s.t);
        j.tip_mm.push_back(1e3 * s.tip_deflection);
      });
      j.ok = r.ok;
      j.failure = r.failure;
    }
    j.cpu_ms = thread_cpu_ms() - c0;
    j.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
  }
  static double thread_cpu_ms() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
  }

  std::vector<Job*> jobs_;
  Progress& bar_;
  std::atomic<int>& finished_;
  std::atomic<std::size_t> next_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::thread> workers_;
};

// Everything one figure needs and what it produced.
struct Figure {
  const FigureDef* def;
  std::string id;
  std::vector<Series> series;  // curve figures, in drawing order
  Job* picture = nullptr;      // pictures
  std::vector<Comparison> comparisons;
  std::vector<std::string> case_files;  // as written in the index: cases/NAME.json
  std::vector<std::string> files;       // written into the output folder
  nlohmann::json manifest;
  std::string note;  // what is drawn, for the index
};

}  // namespace

int cmd_figures(const FiguresArgs& a) {
  const char* cmd = "slidelink figures";
  const auto wall0 = std::chrono::steady_clock::now();
  if (a.jobs < 0 || a.jobs > 64) return std::fprintf(stderr, "%s: error: --jobs must be in [0, 64]\n", cmd), bad_input;
  if (a.modes < 4 || a.modes > 200)
    return std::fprintf(stderr, "%s: error: --modes must be in [4, 200]\n", cmd), bad_input;
  // Which figures: all, or --only N,N,... (4 or fig04).
  std::vector<const FigureDef*> chosen;
  if (a.only.empty()) {
    for (const FigureDef& d : kFigures) chosen.push_back(&d);
  } else {
    std::stringstream ss(a.only);
    for (std::string tok; std::getline(ss, tok, ',');) {
      std::string num = tok.rfind("fig", 0) == 0 ? tok.substr(3) : tok;
      const FigureDef* found = nullptr;
      for (const FigureDef& d : kFigures)
        if (!num.empty() && num.find_first_not_of("0123456789") == std::string::npos && std::stoi(num) == d.number)
          found = &d;
      if (!found) {
        std::fprintf(stderr, "%s: error: --only: no figure '%s' (the paper's section 4 has figures 2 to 14)\n", cmd,
                     tok.c_str());
        return bad_input;
      }
      if (std::find(chosen.begin(), chosen.end(), found) == chosen.end()) chosen.push_back(found);
    }
    std::sort(chosen.begin(), chosen.end(), [](auto* x, auto* y) { return x->number < y->number; });
  }
  const std::string cases = cases_dir(a.cases);

  // The jobs, each once, loaded (and so validated) before anything runs.
  std::map<std::string, Job> jobs;
  int code = ok;
  auto job = [&](const char* case_name, const std::vector<std::string>& sets, double record_interval,
                 double weight) -> Job* {
    std::string key = std::string(case_name) + "|" + std::to_string(record_interval);
    for (const std::string& s : sets) key += "|" + s;
    auto [it, fresh] = jobs.try_emplace(key);
    if (fresh) {
      Job& j = it->second;
      j.case_name = case_name, j.sets = sets, j.record_interval = record_interval, j.weight = weight;
      std::optional<Model> m = load(cmd, cases + "/" + case_name + ".json", sets, code);
      if (!m) return nullptr;
      j.model.emplace(*m);
    }
    return &it->second;
  };
  std::vector<Figure> figures;
  for (const FigureDef* d : chosen) {
    Figure f;
    f.def = d, f.id = fig_id(d->number);
    const std::vector<std::string> ref = reference_sets(a.modes);
    auto add = [&](const std::string& lbl, const std::string& column, const char* c, const std::vector<std::string>& s,
                   Rgba colour, float width, double weight) {
      Job* j = job(c, s, 0.0, weight);
      f.series.push_back(Series{lbl, column, j, colour, width, s, c});
      return j != nullptr;
    };
    bool loaded = true;
    const Rgba kRef{40, 40, 40, 255}, kPaperC = series_colour(0), kCons = series_colour(1);
    const Rgba kPaperM = series_colour(2), kConsM = series_colour(3);
    // Widths: each curve narrower than those under it, so that coinciding curves stay visible.
    constexpr float kMid = 3.5f;
    switch (d->kind) {
      case Kind::reference:
        // The reference drawn first and widest, the paper's curve over it, the consistent one thin on top.
        loaded = add("converged reference (spectral, " + std::to_string(a.modes) + " modes)", "reference", d->without,
                     ref, kRef, 5.0f, 40.0) &&
                 add("paper formulation, n = 4 (the paper's FEM)", "paper_n4", d->without, kPaper, kPaperC, kMid, 1) &&
                 add("consistent formulation, n = 4", "consistent_n4", d->without, kConsistent, kCons, 0, 1);
        f.case_files = {d->without};
        break;
      case Kind::end_mass:
        loaded = add("paper, no end mass", "paper_no_end_mass", d->without, kPaper, kPaperC, kMid, 1) &&
                 add("paper, 2 kg end mass", "paper_end_mass", d->with, kPaper, kPaperM, kMid, 1) &&
                 add("consistent, no end mass", "consistent_no_end_mass", d->without, kConsistent, kCons, 0, 1) &&
                 add("consistent, 2 kg end mass", "consistent_end_mass", d->with, kConsistent, kConsM, 0, 1);
        f.case_files = {d->without, d->with};
        break;
      case Kind::mechanism:
      case Kind::configuration:
        f.picture = job(d->without, {}, 0.02, 1.0);
        loaded = f.picture != nullptr;
        f.case_files = {d->without};
        break;
      case Kind::strip:
        f.picture = job(d->without, {}, 0.05, 1.0);
        loaded = f.picture != nullptr;
        f.case_files = {d->without};
        break;
    }
    if (!loaded) return code;
    figures.push_back(std::move(f));
  }

  std::error_code ec;
  fs::create_directories(fs::path(a.out) / "cases", ec);
  if (ec) return std::fprintf(stderr, "%s: error: cannot create %s: %s\n", cmd, a.out.c_str(), ec.message().c_str()), io_error;

  const int threads =
      a.jobs > 0 ? a.jobs : std::max(1, std::min(static_cast<int>(std::thread::hardware_concurrency()), 8));
  std::vector<Job*> queue;
  for (auto& [key, j] : jobs) queue.push_back(&j);
  Progress bar("figures", "tasks", static_cast<double>(queue.size() + figures.size()), a.quiet);
  std::atomic<int> finished{0};
  bar.update(0);
  std::string failure;
  double wait_s = 0.0, draw_s = 0.0;  // this thread: waiting for runs, drawing and writing
  try {
    Runner runner(queue, threads, bar, finished);
    Canvas plot_canvas(kPlotW, kPlotH, plot_font_px(kPlotH));
    std::optional<Canvas> scene_canvas;
    for (Figure& f : figures) {
      const FigureDef& d = *f.def;
      const std::string png = f.id + ".png";
      const auto w0 = std::chrono::steady_clock::now();
      for (const Series& s : f.series) runner.wait(*s.job);
      if (f.picture) runner.wait(*f.picture);
      const auto w1 = std::chrono::steady_clock::now();
      wait_s += std::chrono::duration<double>(w1 - w0).count();
      for (const Series& s : f.series)
        if (!s.job->ok && failure.empty()) failure = s.case_name + (": " + s.job->failure);
      if (f.picture && !f.picture->ok && failure.empty()) failure = f.picture->case_name + ": " + f.picture->failure;
      if (!failure.empty()) break;

      nlohmann::json& mf = f.manifest;
      mf["number"] = d.number;
      mf["id"] = f.id;
      mf["caption"] = d.caption;
      mf["png"] = png;
      for (const std::string& c : f.case_files) mf["cases"].push_back("cases/" + c + ".json");
      Image img;
      if (!f.series.empty()) {
        // Curves: PNG, CSV of what is drawn, differences.
        std::vector<PlotSeries> ps;
        for (const Series& s : f.series) {
          PlotSeries p{s.label, s.job->t, s.job->tip_mm};
          p.colour = s.colour, p.width = s.width;
          ps.push_back(std::move(p));
        }
        PlotOptions po;
        po.width = kPlotW, po.height = kPlotH, po.title = d.title;
        const PlotAxes ax = render_plot(ps, po, plot_canvas, img);
        const std::size_t rows = f.series[0].job->t.size();
        std::string csv = "t";
        for (const Series& s : f.series) {
          if (s.job->t.size() != rows) throw std::runtime_error(f.id + ": the curves have different sample times");
          csv += "," + s.column;
        }
        csv += "\n";
        char buf[40];
        for (std::size_t r = 0; r < rows; ++r) {
          std::snprintf(buf, sizeof buf, "%.10g", f.series[0].job->t[r]);
          csv += buf;
          for (const Series& s : f.series) std::snprintf(buf, sizeof buf, ",%.10g", s.job->tip_mm[r]), csv += buf;
          csv += "\n";
        }
        write_file_atomic((fs::path(a.out) / (f.id + ".csv")).string(), csv);
        f.files.push_back(f.id + ".csv");
        mf["csv"] = f.id + ".csv";
        mf["axes"] = {{"x0", ax.x0}, {"x1", ax.x1}, {"y0", ax.y0}, {"y1", ax.y1}, {"left", ax.left},
                      {"right", ax.right}, {"top", ax.top}, {"bottom", ax.bottom},
                      {"legend", {ax.legend_left, ax.legend_top, ax.legend_right, ax.legend_bottom}}};
        for (std::size_t i = 0; i < f.series.size(); ++i) {
          const Series& s = f.series[i];
          mf["series"].push_back({{"label", s.label}, {"column", s.column}, {"case", "cases/" + std::string(s.case_name) + ".json"},
                                  {"sets", s.sets}, {"colour", {s.colour.r, s.colour.g, s.colour.b}},
                                  {"width", plot_line_width(ps[i], plot_canvas.font_px())}});
        }
        auto compare = [&](std::size_t i, std::size_t ref, const std::string& what) {
          const ErrorMetrics e = error_metrics(f.series[i].job->tip_mm, f.series[ref].job->tip_mm);
          f.comparisons.push_back({what, e});
          mf["differences"].push_back({{"what", what}, {"series", f.series[i].column},
                                       {"against", f.series[ref].column}, {"rms_of_peak", e.rms / e.peak_ref},
                                       {"max_of_peak", e.max_abs / e.peak_ref}, {"peak_mm", e.peak_ref}});
        };
        if (d.kind == Kind::reference) {
          compare(1, 0, "paper n = 4 against the reference");
          compare(2, 0, "consistent n = 4 against the reference");
          compare(1, 2, "paper against consistent, n = 4");
          f.note = "The paper's FEM curve is its formulation on its mesh (paper formulation, n = 4); the paper "
                   "compares it with its assumed-modes solution, here stands a converged reference (the spectral "
                   "Galerkin model, " + std::to_string(a.modes) + " modes, consistent formulation), with the "
                   "consistent formulation at n = 4 as a third curve.";
          if (f.series[1].job->model->rotates)
            f.note += " The hub turns while the beam slides: the paper formulation's convective terms add a "
                      "forcing of the size of the Coriolis term, so it stands off the converged answer by far more "
                      "than its mesh error (docs/figures.md).";
        } else {
          compare(0, 2, "paper against consistent, no end mass");
          compare(1, 3, "paper against consistent, 2 kg end mass");
          compare(1, 0, "with against without the end mass (paper)");
          f.note = "The paper formulation at n = 4 (the paper's curves) with and without the 2 kg end mass, each "
                   "with the consistent formulation at n = 4 beside it.";
          if (f.series[0].job->model->rotates)
            f.note += " The joints turn while the beam slides, where the two formulations part (docs/figures.md).";
        }
      } else if (d.kind == Kind::strip) {
        ContactSheetOptions o;
        o.times.assign(std::begin(kStripTimes), std::end(kStripTimes));
        o.frames = static_cast<int>(o.times.size());
        o.columns = 1, o.tile_width = kSceneW, o.tile_height = 150, o.gap = 3, o.status = true;
        img = render_contact_sheet(*f.picture->record, o);
        f.note = "The paper's case at n = 4 (fig. 4's deployment, 1.8 -> 3.0 m at 0.3 m/s) at t = 0, 0.8, 1.6, "
                 "2.4, 3.2 and 4 s: frozen elements inside the hub (grey), the transition element (orange, outlined), "
                 "free elements (blue), nodes; each strip names the transition element and its free length.";
      } else {
        if (!scene_canvas) scene_canvas.emplace(kSceneW, kSceneH, 1.3f * font_px_for(kSceneH));
        const RunRecord& run = *f.picture->record;
        const bool config1 = std::string(d.without).find("config1") != std::string::npos;
        if (d.kind == Kind::mechanism) {
          const std::size_t k = std::min(run.frames.size() - 1, static_cast<std::size_t>(std::lround(2.0 / run.interval)));
          img = render_mechanism(run, k, *scene_canvas, d.title,
                                 "planar arm: base joint, rigid shoulder, revolute joint, prismatic hub, sliding "
                                 "flexible link");
        } else {
          char sub[200];
          std::snprintf(sub, sizeof sub, "start (faint) and end (t = %.0f s) positions, the tip's path",
                        run.frames.back().t);
          img = render_configuration(run, *scene_canvas, d.title, sub, "P\u2080 (start)",
                                     config1 ? "P\u2081 (end)" : "P\u2082 (end)");
        }
        f.note = d.kind == Kind::mechanism
                     ? "The scene renderer's drawing of the arm in configuration 2 at t = 2 s (deflection magnified), "
                       "its parts named."
                     : "The scene renderer's drawing of the manoeuvre: the start position faint, the end position "
                       "(t = 6 s, after 4 s of motion and 2 s of free vibration) and the tip's path (deflection "
                       "magnified, the factor bottom right).";
      }
      write_png((fs::path(a.out) / png).string(), img);
      f.files.insert(f.files.begin(), png);
      for (const std::string& c : f.case_files) {
        fs::copy_file(cases + "/" + c + ".json", fs::path(a.out) / "cases" / (c + ".json"),
                      fs::copy_options::overwrite_existing);
      }
      mf["note"] = f.note;
      draw_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - w1).count();
      bar.update(++finished);
    }
  } catch (const RenderError& e) {
    bar.finish();
    std::fprintf(stderr, "%s: error: %s\n", cmd, e.what());
    return io_error;
  } catch (const fs::filesystem_error& e) {
    bar.finish();
    std::fprintf(stderr, "%s: error: %s\n", cmd, e.what());
    return io_error;
  }
  bar.finish();
  if (!failure.empty()) {
    std::fprintf(stderr, "%s: numerical failure: %s (no index written)\n", cmd, failure.c_str());
    return numerical_failure;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  double cpu_ms = 0;
  for (auto& [k, j] : jobs) cpu_ms += j.cpu_ms;

  // The manifest (tests, scripts) and the index page.
  nlohmann::json manifest;
  manifest["wall_s"] = wall_s;
  manifest["threads"] = threads;
  manifest["runs"] = jobs.size();
  manifest["runs_cpu_s"] = 1e-3 * cpu_ms;
  manifest["draw_s"] = draw_s;  // drawing and writing the figures (this thread)
  manifest["wait_s"] = wait_s;  // this thread waiting for runs
  manifest["reference_modes"] = a.modes;
  for (Figure& f : figures) manifest["figures"].push_back(f.manifest);
  write_file_atomic((fs::path(a.out) / "figures.json").string(), manifest.dump(1) + "\n");

  std::ostringstream h;
  char buf[256];
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       "<title>slidelink: the figures of Al-Bedoor &amp; Khulief 1997, section 4</title>\n"
       "<style>body{font-family:sans-serif;max-width:960px;margin:2em auto;padding:0 1em;color:#222}"
       "img{max-width:100%;border:1px solid #ccc}section{margin:2.5em 0}.cap{font-style:italic}"
       "table{border-collapse:collapse;margin:.6em 0}td,th{border:1px solid #ccc;padding:.2em .6em;text-align:left}"
       "td.n{text-align:right;font-family:monospace}code{background:#f3f3f3;padding:0 .2em}</style></head><body>\n"
       "<h1>The paper's figures, regenerated</h1>\n"
       "<p>Al-Bedoor &amp; Khulief, \"General planar dynamics of a sliding flexible link\", J. Sound Vib. 1997, "
       "section 4, figures 2 to 14, from the case files in <code>cases/</code> (copies in <a href=\"cases/\">cases/</a>). "
       "Curves: tip deflection [mm] against time; each curve figure's data is in its CSV. Differences are of the "
       "second curve's peak |tip deflection|: RMS and max over the samples (every 5 ms).</p>\n";
  std::snprintf(buf, sizeof buf,
                "<p>Made by <code>slidelink figures --out %s</code> in %.2f s wall on %d threads (%zu runs, %.2f s of "
                "simulation CPU).</p>\n",
                html_escape(a.out).c_str(), wall_s, threads, jobs.size(), 1e-3 * cpu_ms);
  h << buf << "<ul>\n";
  for (const Figure& f : figures)
    h << "<li><a href=\"#" << f.id << "\">Figure " << f.def->number << "</a>: " << html_escape(f.def->caption) << "</li>\n";
  h << "</ul>\n";
  for (const Figure& f : figures) {
    h << "<section id=\"" << f.id << "\">\n<h2>Figure " << f.def->number << "</h2>\n";
    h << "<img src=\"" << f.id << ".png\" alt=\"" << html_escape(f.def->title) << "\">\n";
    h << "<p class=\"cap\">Paper: Figure " << f.def->number << ". " << html_escape(f.def->caption) << "</p>\n";
    h << "<p>Here: " << html_escape(f.note) << "</p>\n";
    if (!f.comparisons.empty()) {
      h << "<table><tr><th>difference</th><th>RMS, of peak</th><th>max, of peak</th><th>peak [mm]</th></tr>\n";
      for (const Comparison& c : f.comparisons) {
        std::snprintf(buf, sizeof buf, "<td class=\"n\">%s</td><td class=\"n\">%s</td><td class=\"n\">%.3f</td>",
                      sci(c.e.rms / c.e.peak_ref).c_str(), sci(c.e.max_abs / c.e.peak_ref).c_str(), c.e.peak_ref);
        h << "<tr><td>" << html_escape(c.what) << "</td>" << buf << "</tr>\n";
      }
      h << "</table>\n";
    }
    h << "<p>Case file" << (f.case_files.size() > 1 ? "s" : "") << ":";
    for (const std::string& c : f.case_files)
      h << " <a href=\"cases/" << c << ".json\"><code>cases/" << c << ".json</code></a>";
    if (!f.series.empty()) h << " &middot; data: <a href=\"" << f.id << ".csv\">" << f.id << ".csv</a>";
    h << "</p>\n";
    if (!f.series.empty()) {
      std::string rep = "slidelink plot";
      for (const Series& s : f.series) {
        rep += " cases/" + std::string(s.case_name) + ".json";
        for (const std::string& x : s.sets) rep += " --set " + x;
        rep += " --label \"" + s.label + "\"";
      }
      rep += " --png " + f.id + ".png";
      h << "<p>The same curves by <code>plot</code>: <code>" << html_escape(rep) << "</code></p>\n";
    }
    h << "</section>\n";
  }
  h << "</body></html>\n";
  write_file_atomic((fs::path(a.out) / "index.html").string(), h.str());
  if (!a.quiet)
    std::fprintf(stderr, "figures: %zu figures -> %s/index.html  (%zu runs on %d threads, %.2f s wall)\n",
                 figures.size(), a.out.c_str(), jobs.size(), threads, wall_s);
  return ok;
}

}  // namespace slidelink::app
