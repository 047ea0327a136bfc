// Work-precision benchmark (issue 4): CPU time against tip-deflection error
// for every integrator over a sweep of step sizes (generalized_alpha) or
// tolerances (dopri5, radau5, cvode_bdf, cvode_adams), per case and per variant.
//
//   time error:  against a tight reference at the same n
//                (dopri5, rtol 1e-12, atol 1e-15; cross-checked by cvode_bdf
//                at rtol 1e-11 when built: "ref_check" in the output) -- or,
//                when the case is linear time-invariant (fixed length, joints
//                held: core/modal.hpp), the exact solution by modal
//                superposition (stderr and the summary note say which)
//   total error: against an n-converged reference (generalized_alpha at
//                --ref-elements, default 64, dt --ref-dt, default 1e-5 s)
//   CPU time:    CLOCK_PROCESS_CPUTIME_ID, median of repeated runs (7 below
//                0.1 s, 3 below 1 s, else 1), the simulate() call with a tip
//                observer (model loading excluded).
// Adaptive methods use atol = 1e-3 rtol (the project's default ratio).
// Output: DIR/work_precision.csv, DIR/<case>[_<variant>]_{time,total}.png
// (log-log, project plot renderer) and a summary table on stdout: the CPU
// time each integrator needs for a time error of 1e-6 of the peak deflection
// (log-log interpolation between the bracketing sweep points), and the
// default solver against the faster CVODE mode at equal error.
//
// Usage (from the repository root):
//   build/bench/work_precision [CASE.json ...] [--out DIR] [--variant LABEL="k=v,k=v"]...
//       [--set k=v]... [--rho-inf 0.9,0.5] [--ref-elements N] [--ref-dt S] [--budget-s S]
//       [--target REL] [--no-default]
// Without CASE arguments: cases/fig04_deploy.json, cases/fig07_deploy_rotate.json,
// cases/fig13_config2_forward_endmass.json and cases/stress/*.json.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/convergence.hpp"
#include "core/integrator.hpp"
#include "core/load.hpp"
#include "core/modal.hpp"
#include "core/simulate.hpp"
#ifdef SLIDELINK_HAVE_SUNDIALS
#include "sundials/cvode_integrator.hpp"
#endif
#ifdef SLIDELINK_HAVE_RENDER
#include "render/plot.hpp"
#include "render/png_io.hpp"
#endif

using namespace slidelink;
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Args {
  std::vector<std::string> cases;
  std::string out = "out/work_precision";
  std::vector<std::pair<std::string, std::vector<std::string>>> variants;  // label, --set list
  std::vector<std::string> sets;         // applied to every case and variant
  std::vector<double> rho_inf;           // extra generalized_alpha curves (default: the case's)
  int ref_elements = 64;
  double ref_dt = 1e-5;                  // [s]
  double budget_s = 2.0;                 // a sweep stops after a run slower than this [s CPU]
  double target = 1e-6;                  // summary: time error / peak
  double total_ref_max_s = 60.0;         // skip the n-converged reference above this estimate [s]
  bool with_default = true;
};

std::vector<std::string> split_sets(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',' || c == ';' || c == ' ') {
      if (!cur.empty()) out.push_back(cur), cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

[[noreturn]] void usage_error(const std::string& msg) {
  std::fprintf(stderr, "work_precision: error: %s\n", msg.c_str());
  std::exit(2);
}

double parse_double(const std::string& key, const char* v) {
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (!end || *end != '\0' || !std::isfinite(x) || x <= 0) usage_error(key + ": expected a positive number, got '" + v + "'");
  return x;
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto val = [&]() -> const char* {
      if (i + 1 >= argc) usage_error(k + ": missing value");
      return argv[++i];
    };
    if (k == "--out") a.out = val();
    else if (k == "--variant") {
      const std::string v = val();
      const auto eq = v.find('=');
      if (eq == std::string::npos || eq == 0) usage_error("--variant: expected LABEL=\"key=value,...\", got '" + v + "'");
      a.variants.emplace_back(v.substr(0, eq), split_sets(v.substr(eq + 1)));
    } else if (k == "--set") a.sets.push_back(val());
    else if (k == "--rho-inf") {
      for (const std::string& r : split_sets(val())) a.rho_inf.push_back(parse_double("--rho-inf", r.c_str()));
    } else if (k == "--ref-elements") a.ref_elements = static_cast<int>(parse_double(k, val()));
    else if (k == "--ref-dt") a.ref_dt = parse_double(k, val());
    else if (k == "--budget-s") a.budget_s = parse_double(k, val());
    else if (k == "--target") a.target = parse_double(k, val());
    else if (k == "--total-ref-max-s") a.total_ref_max_s = parse_double(k, val());
    else if (k == "--no-default") a.with_default = false;
    else if (k == "-h" || k == "--help") {
      std::puts("work_precision [CASE.json ...] [--out DIR] [--variant LABEL=\"k=v,...\"]... [--set k=v]...\n"
                "  [--rho-inf R,...] [--ref-elements N] [--ref-dt S] [--budget-s S] [--target REL]\n"
                "  [--total-ref-max-s S] [--no-default]");
      std::exit(0);
    } else if (!k.empty() && k[0] == '-') usage_error("unknown option " + k);
    else a.cases.push_back(k);
  }
  if (a.cases.empty()) {
    for (const char* c : {"cases/fig04_deploy.json", "cases/fig07_deploy_rotate.json",
                          "cases/fig13_config2_forward_endmass.json"})
      a.cases.push_back(c);
    std::vector<std::string> stress;
    if (fs::is_directory("cases/stress"))
      for (const auto& e : fs::directory_iterator("cases/stress"))
        if (e.path().extension() == ".json") stress.push_back(e.path().string());
    std::sort(stress.begin(), stress.end());
    a.cases.insert(a.cases.end(), stress.begin(), stress.end());
  }
  if (a.with_default) a.variants.insert(a.variants.begin(), {"default", {}});
  if (a.variants.empty()) usage_error("--no-default without --variant: nothing to run");
  return a;
}

Model load_or_exit(const std::string& path, const std::vector<std::string>& sets) {
  try {
    return load_case(path, sets);
  } catch (const LoadError& e) {
    std::fprintf(stderr, "work_precision: error: %s: %s\n", path.c_str(), e.what());
    std::exit(2);
  }
}

// One timed point: median CPU of repeated runs, the trace of the last.
struct Timed {
  TipTrace trace;
  double median_ms = kNaN;
  int repeats = 0;
};
Timed timed_run(const Model& m) {
  Timed t;
  std::vector<double> ms;
  t.trace = tip_trace(m, m.output_interval);
  ms.push_back(t.trace.cpu_ms);
  if (t.trace.result.ok) {
    const int R = ms[0] > 1000 ? 1 : ms[0] > 100 ? 3 : 7;
    while (static_cast<int>(ms.size()) < R) ms.push_back(tip_trace(m, m.output_interval).cpu_ms);
  }
  std::sort(ms.begin(), ms.end());
  t.median_ms = ms[ms.size() / 2];
  t.repeats = static_cast<int>(ms.size());
  return t;
}

struct Point {
  std::string integrator;    // curve label
  std::string param;         // "dt" or "rtol"
  double value = 0;          // dt [s] or rtol
  double rho_inf = kNaN;
  Timed run;
  ErrorMetrics time_err, total_err;  // [m]
  bool has_total = false;
};

// CPU time at relative error `target` along one curve (points in sweep order):
// log-log interpolation between the first point at or below the target and
// the one before it. NaN when never reached.
double cpu_at(const std::vector<const Point*>& curve, double target, double peak) {
  for (size_t i = 0; i < curve.size(); ++i) {
    const double e = curve[i]->time_err.max_abs / peak;
    if (!(e <= target)) continue;
    if (i == 0) return curve[0]->run.median_ms;  // the coarsest point already meets it
    const double e0 = curve[i - 1]->time_err.max_abs / peak, c0 = curve[i - 1]->run.median_ms;
    const double c1 = curve[i]->run.median_ms;
    if (!(e0 > e) || !(c0 > 0) || !(c1 > 0) || !(e > 0)) return c1;
    const double f = std::log(target / e0) / std::log(e / e0);
    return std::exp(std::log(c0) + f * (std::log(c1) - std::log(c0)));
  }
  return kNaN;
}

std::string fmt(double x, const char* f = "%.3g") {
  if (!std::isfinite(x)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

struct CaseResult {
  std::string name, variant;
  std::string default_curve;  // the curve of the case's own solver.method (the default unless set)
  double peak = 0, ref_check = kNaN, ref_ms = 0;
  std::string note;
  std::vector<Point> points;
};

#ifdef SLIDELINK_HAVE_RENDER
void plot_case(const CaseResult& c, bool total, const std::string& path) {
  std::map<std::string, render::PlotSeries> by;
  std::vector<std::string> order;
  for (const Point& p : c.points) {
    if (!p.run.trace.result.ok || (total && !p.has_total)) continue;
    if (!by.count(p.integrator)) order.push_back(p.integrator), by[p.integrator].label = p.integrator;
    auto& s = by[p.integrator];
    s.x.push_back((total ? p.total_err.max_abs : p.time_err.max_abs) / c.peak);
    s.y.push_back(p.run.median_ms);
  }
  std::vector<render::PlotSeries> series;
  for (const auto& k : order) series.push_back(by[k]);
  if (series.empty()) return;
  render::PlotOptions po;
  po.width = 900, po.height = 620;
  po.log_x = po.log_y = true;
  po.markers = true;
  po.title = c.name + (c.variant == "default" ? "" : " [" + c.variant + "]") +
             (total ? ": total error (vs n-converged)" : ": time-integration error (same n)");
  po.x_label = std::string(total ? "total" : "time-integration") + " error: max |tip - ref| / peak";
  po.y_label = "CPU time [ms] (median)";
  render::Image img;
  try {
    render::render_plot(series, po, img);
    render::write_png(path, img);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "work_precision: plot %s: %s\n", path.c_str(), e.what());
  }
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifdef SLIDELINK_HAVE_SUNDIALS
  register_sundials_integrators();
#endif
  const Args a = parse(argc, argv);
  // Validate every case and variant before the first run.
  for (const auto& c : a.cases)
    for (const auto& [label, vs] : a.variants) {
      auto s = a.sets;
      s.insert(s.end(), vs.begin(), vs.end());
      (void)load_or_exit(c, s);
    }
  fs::create_directories(a.out);

  std::vector<std::string> methods = {"generalized_alpha", "dopri5", "radau5", "radau9"};
  if (has_integrator(Method::cvode_bdf)) methods.push_back("cvode_bdf");
  if (has_integrator(Method::cvode_adams)) methods.push_back("cvode_adams");
  // From 1e-2: the loose end is where generalized-alpha is cheapest; an
  // explicit method may blow up there, so a failed point ends nothing.
  const std::vector<double> rtols = {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11};

  std::vector<CaseResult> results;
  for (const auto& path : a.cases)
    for (const auto& [label, vs] : a.variants) {
      auto sets = a.sets;
      sets.insert(sets.end(), vs.begin(), vs.end());
      const Model base = load_or_exit(path, sets);
      CaseResult cr;
      cr.name = base.name, cr.variant = label;
      cr.default_curve = base.solver.method == Method::generalized_alpha
                             ? "generalized_alpha rho_inf=" + fmt(base.solver.rho_inf, "%g")
                             : to_string(base.solver.method);
      std::fprintf(stderr, "== %s [%s] (n=%d, %s, %g s)\n", base.name.c_str(), label.c_str(),
                   base.beam.elements, to_string(base.formulation), base.duration);
      // Time reference at the same n: exact (modal superposition) for a linear
      // time-invariant case, else dopri5 at rtol 1e-12.
      std::string lti_why;
      const double r0 = cpu_ms();
      std::optional<TipTrace> exact = exact_lti_tip_trace(base, base.output_interval, &lti_why);
      TipTrace ref;
      if (exact) {
        ref = std::move(*exact);
        cr.note = "time reference: exact LTI modal superposition";
      } else {
        const Model ref_m = vary(base, {"solver.method=dopri5", "solver.rtol=1e-12", "solver.atol=1e-15"});
        ref = tip_trace(ref_m, base.output_interval);
      }
      const std::string ref_name = exact ? "exact (LTI modal superposition, core/modal.hpp)"
                                         : "dopri5 rtol 1e-12 (not LTI: " + lti_why + ")";
      cr.ref_ms = cpu_ms() - r0;
      if (!ref.result.ok) {
        cr.note = "reference (dopri5 rtol 1e-12) failed: " + ref.result.failure;
        std::fprintf(stderr, "   %s: skipped\n", cr.note.c_str());
        results.push_back(std::move(cr));
        continue;
      }
      cr.peak = ref.peak();
      if (!(cr.peak > 0)) cr.peak = 1.0;
      if (has_integrator(Method::cvode_bdf)) {
        const Model chk = vary(base, {"solver.method=cvode_bdf", "solver.rtol=1e-11", "solver.atol=1e-14"});
        const TipTrace c = tip_trace(chk, base.output_interval);
        if (c.result.ok) cr.ref_check = error_metrics(c.tip, ref.tip).max_abs / cr.peak;
      }
      std::fprintf(stderr, "   time reference: %s, %.3g ms CPU, peak %.4g m, cvode_bdf 1e-11 differs by %s of peak\n",
                   ref_name.c_str(), cr.ref_ms, cr.peak, fmt(cr.ref_check).c_str());

      // The sweeps.
      double ga_ms_per_step = kNaN;  // for the cost estimate of the n-converged reference
      long ga_steps = 0;
      for (const std::string& meth : methods) {
        const bool ga = meth == "generalized_alpha";
        std::vector<double> rhos = {base.solver.rho_inf};
        if (ga)
          for (double r : a.rho_inf)
            if (std::find(rhos.begin(), rhos.end(), r) == rhos.end()) rhos.push_back(r);
        for (double rho : ga ? rhos : std::vector<double>{kNaN}) {
          const std::string curve = ga ? "generalized_alpha rho_inf=" + fmt(rho, "%g") : meth;
          const int npts = ga ? 13 : static_cast<int>(rtols.size());
          for (int k = 0; k < npts; ++k) {
            std::vector<std::string> sets = {"solver.method=" + meth};
            Point p;
            p.integrator = curve;
            if (ga) {
              sets.push_back(setting("solver.dt", 4e-3 / std::pow(2.0, k)));
              sets.push_back(setting("solver.rho_inf", rho));
            } else {
              sets.push_back(setting("solver.rtol", rtols[static_cast<size_t>(k)]));
              sets.push_back(setting("solver.atol", 1e-3 * rtols[static_cast<size_t>(k)]));
            }
            const Model m = vary(base, sets);
            if (ga)
              p.param = "dt", p.value = m.solver.dt, p.rho_inf = rho;
            else
              p.param = "rtol", p.value = m.solver.rtol;
            p.run = timed_run(m);
            const bool okr = p.run.trace.result.ok;
            if (okr) p.time_err = error_metrics(p.run.trace.tip, ref.tip);
            if (okr && ga && k == 0) ga_ms_per_step = p.run.median_ms / std::max(1L, p.run.trace.result.stats.steps), ga_steps = p.run.trace.result.stats.steps;
            std::fprintf(stderr, "   %-28s %s=%-9.3g %9.3f ms (x%d) %8ld steps  time err %s of peak%s\n",
                         curve.c_str(), p.param.c_str(), p.value, p.run.median_ms, p.run.repeats,
                         p.run.trace.result.stats.steps, fmt(p.time_err.max_abs / cr.peak).c_str(),
                         okr ? "" : ("  FAILED: " + p.run.trace.result.failure).c_str());
            const double ms = p.run.median_ms;
            const double rel = p.time_err.max_abs / cr.peak;
            cr.points.push_back(std::move(p));
            if (ms > 1e3 * a.budget_s || (okr && rel < 1e-11)) break;
          }
        }
      }

      // n-converged reference for the total error.
      const double est_s = ga_ms_per_step * 1e-3 * static_cast<double>(ga_steps) * (4e-3 / a.ref_dt) *
                           std::max(1.0, static_cast<double>(a.ref_elements) / base.beam.elements) * 0.5;
      if (!(est_s <= a.total_ref_max_s)) {
        char b[160];
        std::snprintf(b, sizeof b, "n-converged reference skipped (estimated %.0f s CPU > %.0f s)", est_s, a.total_ref_max_s);
        cr.note += (cr.note.empty() ? "" : "; ") + std::string(b);
        std::fprintf(stderr, "   %s\n", b);
      } else {
        const Model tm = vary(base, {"beam.elements=" + std::to_string(a.ref_elements),
                                     "solver.method=generalized_alpha", setting("solver.dt", a.ref_dt)});
        const TipTrace tr = tip_trace(tm, base.output_interval);
        if (!tr.result.ok) {
          cr.note += (cr.note.empty() ? "" : "; ") + ("n-converged reference failed: " + tr.result.failure);
        } else {
          for (Point& p : cr.points)
            if (p.run.trace.result.ok) p.total_err = error_metrics(p.run.trace.tip, tr.tip), p.has_total = true;
          const ErrorMetrics d = error_metrics(ref.tip, tr.tip);
          std::fprintf(stderr, "   n-converged reference: n=%d dt=%g s, %.0f ms CPU; discretisation error of n=%d: %.3g of peak\n",
                       a.ref_elements, a.ref_dt, tr.cpu_ms, base.beam.elements, d.max_abs / cr.peak);
        }
      }
      results.push_back(std::move(cr));
    }

  // CSV.
  {
    std::string csv =
        "case,variant,integrator,param,value,rho_inf,cpu_ms_median,repeats,steps,rejected,rhs_evals,ok,"
        "time_err_max,time_err_rms,time_err_max_rel,total_err_max,total_err_rms,total_err_max_rel,peak,ref_check\n";
    char row[768];
    for (const CaseResult& c : results)
      for (const Point& p : c.points) {
        const RunStats& st = p.run.trace.result.stats;
        const bool ok = p.run.trace.result.ok;
        std::snprintf(row, sizeof row, "%s,%s,%s,%s,%.6g,%.3g,%.6g,%d,%ld,%ld,%ld,%d,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.3e\n",
                      c.name.c_str(), c.variant.c_str(), p.integrator.c_str(), p.param.c_str(), p.value,
                      p.rho_inf, p.run.median_ms, p.run.repeats, st.steps, st.rejected, st.rhs_evals, ok ? 1 : 0,
                      ok ? p.time_err.max_abs : kNaN, ok ? p.time_err.rms : kNaN, ok ? p.time_err.max_abs / c.peak : kNaN,
                      p.has_total ? p.total_err.max_abs : kNaN, p.has_total ? p.total_err.rms : kNaN,
                      p.has_total ? p.total_err.max_abs / c.peak : kNaN, c.peak, c.ref_check);
        csv += row;
      }
    const std::string path = a.out + "/work_precision.csv";
    try {
      AtomicFile f(path);
      std::fputs(csv.c_str(), f.get());
      f.commit();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "work_precision: error: %s\n", e.what());
      return 1;
    }
    std::fprintf(stderr, "wrote %s\n", path.c_str());
  }
#ifdef SLIDELINK_HAVE_RENDER
  for (const CaseResult& c : results) {
    const std::string stem = a.out + "/" + c.name + (c.variant == "default" ? "" : "_" + c.variant);
    plot_case(c, false, stem + "_time.png");
    plot_case(c, true, stem + "_total.png");
  }
#endif

  // Summary.
  std::printf("\nCPU ms to reach a time-integration error of %g of peak (max over the run; log-log interpolation; '-' = not reached)\n",
              a.target);
  std::vector<std::string> curves;
  for (const CaseResult& c : results)
    for (const Point& p : c.points)
      if (std::find(curves.begin(), curves.end(), p.integrator) == curves.end()) curves.push_back(p.integrator);
  std::printf("%-36s %-9s", "case", "variant");
  for (const auto& k : curves) std::printf(" %26s", k.c_str());
  std::printf("  %-s\n", "default vs best CVODE at equal error (ratio CPU_default / CPU_cvode at 1e-3..1e-9)");
  for (const CaseResult& c : results) {
    std::printf("%-36s %-9s", c.name.c_str(), c.variant.c_str());
    std::map<std::string, std::vector<const Point*>> by;
    for (const Point& p : c.points)
      if (p.run.trace.result.ok) by[p.integrator].push_back(&p);
    for (const auto& k : curves) {
      const double ms = by.count(k) ? cpu_at(by[k], a.target, c.peak) : kNaN;
      double best = kNaN;
      for (const Point* p : by[k]) best = std::isfinite(best) ? std::min(best, p->time_err.max_abs / c.peak) : p->time_err.max_abs / c.peak;
      std::printf(" %26s", std::isfinite(ms) ? fmt(ms, "%.3f").c_str() : ("- (best " + fmt(best, "%.1e") + ")").c_str());
    }
    // The case's own (default) solver against the faster CVODE mode.
    std::string cmp;
    const std::string& def = c.default_curve;
    for (double e = 1e-3; e >= 1e-9 * 0.99; e /= 10) {
      const double g = by.count(def) ? cpu_at(by[def], e, c.peak) : kNaN;
      double cv = kNaN;
      for (const char* m : {"cvode_bdf", "cvode_adams"})
        if (by.count(m)) {
          const double x = cpu_at(by[m], e, c.peak);
          if (std::isfinite(x)) cv = std::isfinite(cv) ? std::min(cv, x) : x;
        }
      cmp += " " + fmt(e, "%.0e") + ":" + (std::isfinite(g) && std::isfinite(cv) ? fmt(g / cv, "%.2g") : "-");
    }
    std::printf(" %s%s\n", cmp.c_str(), c.note.empty() ? "" : ("  [" + c.note + "]").c_str());
  }
  return 0;
}
