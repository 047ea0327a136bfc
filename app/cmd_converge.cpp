// converge, estimate: converged references and error estimates (issue 4).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "core/atomic_file.hpp"
#include "core/convergence.hpp"
#include "core/load.hpp"

namespace slidelink::app {

namespace {

// Tight time integration for the mesh study, unless the user sets solver.*:
// generalized-alpha at dt = 2.5e-5 s keeps the time error of the paper cases
// below 1e-6 of the peak (bench/work_precision measures it) while its cost
// stays linear in n; dopri5 at tight rtol would pay for the stable step of
// the finest mesh.
const char* const kTight[] = {"solver.method=generalized_alpha", "solver.dt=2.5e-5"};

struct ConvergeArgs {
  std::string case_path, csv;
  std::vector<std::string> sets;
  std::vector<int> elements{4, 8, 16, 32, 64};
  bool as_is = false;
  bool quiet = false;  // no progress line
  std::string reference = "finest";  // or "spectral"
};

// The spectral reference's expected cost against the FE levels' together
// (for the time left): 40 modes at rtol 1e-9 follow the fast modes that a
// tip-load start excites (fig04: 4.7 s, docs/spectral.md, against 1.8 s
// for n = 4..64) and are cheap on a start at rest (fig11: 0.41 s against 2.9 s).
double reference_weight(const Model& m) { return m.initial_tip_deflection != 0.0 ? 2.6 : 0.15; }

// The spectral reference for `converge --reference spectral`, unless the user
// sets beam.modes or solver.*: 40 modes at rtol 1e-9 are within ~1e-6 of peak
// of the converged answer on fig04 (docs/spectral.md).
std::vector<std::string> spectral_reference_sets(const std::vector<std::string>& sets) {
  std::vector<std::string> s = sets;
  s.push_back("beam.discretisation=spectral");
  auto has = [&](const char* prefix) {
    return std::any_of(sets.begin(), sets.end(), [&](const std::string& x) { return x.rfind(prefix, 0) == 0; });
  };
  if (!has("beam.modes")) s.push_back("beam.modes=40");
  if (!has("solver.")) s.insert(s.end(), {"solver.rtol=1e-9", "solver.atol=1e-16"});
  return s;
}

bool user_sets_solver(const std::vector<std::string>& sets) {
  return std::any_of(sets.begin(), sets.end(), [](const std::string& s) { return s.rfind("solver.", 0) == 0; });
}

std::string fmt_e(double x) {
  if (!std::isfinite(x)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3e", x);
  return b;
}
std::string fmt_g(double x) {
  if (!std::isfinite(x)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", x);
  return b;
}

bool write_csv(const std::string& path, const std::string& text, const char* cmd) {
  if (path.empty()) return true;
  try {
    AtomicFile f(path);
    std::fputs(text.c_str(), f.get());
    f.commit();
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", cmd, e.what());
    return false;
  }
}

// The table of `converge --reference spectral`: every level's true error.
int report_against_reference(const ConvergeArgs& a, const Model& first, const Model& rm, const TipTrace& ref,
                             const MeshStudy& st) {
  const double pk = ref.peak() > 0 ? ref.peak() : 1.0;
  std::printf("%s: tip deflection against the spectral reference (%d modes, rtol %g, %.0f ms; peak %.6g m)\n"
              "FE levels: %s, %s\n",
              first.name.c_str(), rm.beam.modes, rm.solver.rtol, ref.cpu_ms, ref.peak(), to_string(first.formulation),
              to_string(first.solver.method));
  std::printf("%6s %11s %10s %11s %10s %7s %7s %11s %9s %9s\n", "n", "max_err[m]", "max/peak", "rms_err[m]",
              "rms/peak", "p_max", "p_rms", "richardson", "rich/true", "cpu_ms");
  std::string csv =
      "elements,max_error,max_error_over_peak,rms_error,rms_error_over_peak,order_max,order_rms,richardson_max,"
      "richardson_over_true,cpu_ms\n";
  for (const MeshLevel& lv : st.levels) {
    const ErrorMetrics& e = lv.vs_reference;
    const double rt = lv.richardson_max / e.max_abs;
    std::printf("%6d %11s %10s %11s %10s %7s %7s %11s %9s %9.1f\n", lv.elements, fmt_e(e.max_abs).c_str(),
                fmt_e(e.max_abs / pk).c_str(), fmt_e(e.rms).c_str(), fmt_e(e.rms / pk).c_str(),
                fmt_g(lv.order_ref_max).c_str(), fmt_g(lv.order_ref_rms).c_str(), fmt_e(lv.richardson_max).c_str(),
                fmt_g(rt).c_str(), lv.trace.cpu_ms);
    char row[512];
    std::snprintf(row, sizeof row, "%d,%.10e,%.10e,%.10e,%.10e,%.6g,%.6g,%.10e,%.6g,%.6g\n", lv.elements, e.max_abs,
                  e.max_abs / pk, e.rms, e.rms / pk, lv.order_ref_max, lv.order_ref_rms, lv.richardson_max, rt,
                  lv.trace.cpu_ms);
    csv += row;
  }
  std::printf("p_* : order from the previous level's error against the reference; richardson: the mesh's own\n"
              "      estimate of n's error from (n, 2n); rich/true: that estimate over the true error (>= 1 bounds it)\n");
  return write_csv(a.csv, csv, "slidelink converge") ? ok : io_error;
}

int converge(const ConvergeArgs& a) {
  const char* cmd = "slidelink converge";
  if (a.elements.size() < 2) {
    std::fprintf(stderr, "%s: error: --elements: need at least two element counts\n", cmd);
    return bad_input;
  }
  for (size_t k = 0; k < a.elements.size(); ++k)
    if (a.elements[k] < 1 || (k > 0 && a.elements[k] <= a.elements[k - 1])) {
      std::fprintf(stderr, "%s: error: --elements: element counts must be >= 1 and increasing\n", cmd);
      return bad_input;
    }
  std::vector<std::string> base;
  const bool tight = !a.as_is && !user_sets_solver(a.sets);
  if (tight) base.assign(std::begin(kTight), std::end(kTight));
  base.insert(base.end(), a.sets.begin(), a.sets.end());
  if (a.reference != "finest" && a.reference != "spectral") {
    std::fprintf(stderr, "%s: error: --reference: expected finest or spectral, got '%s'\n", cmd, a.reference.c_str());
    return bad_input;
  }
  const bool spectral = a.reference == "spectral";
  // Validate every level before the first run (bad input exits 2 at once).
  std::optional<Model> first, ref_model;
  try {
    if (spectral) ref_model.emplace(load_case(a.case_path, spectral_reference_sets(a.sets)));
    for (int n : a.elements) {
      auto s = base;
      s.push_back("beam.elements=" + std::to_string(n));
      const Model m = load_case(a.case_path, s);
      if (n == a.elements.front()) first.emplace(m);
    }
  } catch (const LoadError& e) {
    std::fprintf(stderr, "%s: error: %s\n", cmd, e.what());
    return bad_input;
  }
  auto model_at = [&](int n) {
    auto s = base;
    s.push_back("beam.elements=" + std::to_string(n));
    return load_case(a.case_path, s);
  };
  // Progress: the reference (when there is one), then the levels, weighted by cost.
  double levels_weight = 0.0;
  for (int n : a.elements) levels_weight += n + 8.0;  // as mesh_study weighs them
  const double ref_weight = spectral ? reference_weight(*first) * levels_weight : 0.0;
  const int runs = static_cast<int>(a.elements.size()) + (spectral ? 1 : 0);
  Progress bar("converge", "runs", runs, a.quiet);
  TipTrace ref;
  const std::string ref_name = "spectral reference";
  if (spectral) {
    ref = tip_trace(*ref_model, first->output_interval, [&](double t) {
      const double f = t / ref_model->duration;
      bar.update(f, f * ref_weight / (ref_weight + levels_weight), ref_name);
    });
    if (!ref.result.ok) {
      bar.finish();
      std::fprintf(stderr, "%s: spectral reference: %s (no CSV written)\n", cmd, ref.result.failure.c_str());
      return numerical_failure;
    }
  }
  const double before = spectral ? 1.0 : 0.0;
  std::vector<std::string> level_names;  // made once: the progress call comes at every sample
  for (int n : a.elements) level_names.push_back("n = " + std::to_string(n));
  const MeshStudy st = mesh_study(model_at, a.elements, first->output_interval, spectral ? &ref : nullptr,
                                  [&](double done, int, double work) {
                                    const std::size_t k = std::min(static_cast<std::size_t>(done), a.elements.size() - 1);
                                    bar.update(before + done, (ref_weight + work * levels_weight) / (ref_weight + levels_weight),
                                               level_names[k]);
                                  });
  bar.finish();
  if (!st.ok) {
    std::fprintf(stderr, "%s: %s (no CSV written)\n", cmd, st.failure.c_str());
    return numerical_failure;
  }
  if (spectral) return report_against_reference(a, *first, *ref_model, ref, st);
  const double pk = st.peak > 0 ? st.peak : 1.0;
  std::printf("%s: mesh convergence of the tip deflection (%s, %s, %s); reference n = %d, peak %.6g m\n",
              first->name.c_str(), to_string(first->formulation), to_string(first->solver.method),
              tight ? "tight: dt 2.5e-5 s" : "solver as set", a.elements.back(), st.peak);
  std::printf("%6s %11s %10s %11s %8s %8s %11s %9s %9s\n", "n", "max_err[m]", "max/peak", "rms_err[m]",
              "p_max", "p_rms", "richardson", "rich/true", "cpu_ms");
  std::string csv =
      "elements,max_error,max_error_over_peak,rms_error,diff_next_max,diff_next_rms,order_max,order_rms,"
      "richardson_max,richardson_rms,cpu_ms\n";
  for (const MeshLevel& lv : st.levels) {
    const bool finest = lv.elements == a.elements.back();
    std::printf("%6d %11s %10s %11s %8s %8s %11s %9s %9.1f\n", lv.elements,
                finest ? "(ref)" : fmt_e(lv.vs_finest.max_abs).c_str(),
                finest ? "" : fmt_e(lv.vs_finest.max_abs / pk).c_str(),
                finest ? "" : fmt_e(lv.vs_finest.rms).c_str(), fmt_g(lv.order_max).c_str(),
                fmt_g(lv.order_rms).c_str(), fmt_e(lv.richardson_max).c_str(),
                finest ? "" : fmt_g(lv.richardson_max / lv.vs_finest.max_abs).c_str(), lv.trace.cpu_ms);
    char row[512];
    std::snprintf(row, sizeof row, "%d,%.10e,%.10e,%.10e,%.10e,%.10e,%.6g,%.6g,%.10e,%.10e,%.6g\n", lv.elements,
                  lv.vs_finest.max_abs, lv.vs_finest.max_abs / pk, lv.vs_finest.rms, lv.diff_next_max,
                  lv.diff_next_rms, lv.order_max, lv.order_rms, lv.richardson_max, lv.richardson_rms,
                  lv.trace.cpu_ms);
    csv += row;
  }
  std::printf("p_* : observed order from the differences of n, 2n, 4n;  richardson: estimated error of n from\n"
              "      (n, 2n) with the order of (n/2, n, 2n); rich/true: that estimate over the error against n = %d\n",
              a.elements.back());
  std::printf("remaining error of n = %d (Richardson, order %s): max %s m (%s of peak), rms %s m\n",
              a.elements.back(), fmt_g(st.order_last).c_str(), fmt_e(st.remaining_max).c_str(),
              fmt_e(st.remaining_max / pk).c_str(), fmt_e(st.remaining_rms).c_str());
  return write_csv(a.csv, csv, cmd) ? ok : io_error;
}

int estimate(const std::string& path, const std::vector<std::string>& sets, bool quiet) {
  int code = ok;
  const std::optional<Model> loaded = load("slidelink estimate", path, sets, code);
  if (!loaded) return code;
  const Model& m = *loaded;
  Progress bar("estimate", "runs", m.solver.method == Method::generalized_alpha ? 5 : 4, quiet);
  const ErrorEstimate e = estimate_errors(m, [&](double done, int, double work) { bar.update(done, work); });
  bar.finish();
  std::printf("%s (%s, %s, n=%d)\n%s", m.name.c_str(), to_string(m.formulation), to_string(m.solver.method),
              m.beam.elements, describe(e).c_str());
  return e.ok ? ok : numerical_failure;
}

}  // namespace

void register_converge_commands(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ConvergeArgs>();
  CLI::App* c = app.add_subcommand(
      "converge", "mesh convergence: tip-deflection error of each n against the finest, observed order, "
                  "Richardson estimate of the remaining error");
  c->add_option("case", a->case_path, "case file (JSON)")->required();
  c->add_option("--elements", a->elements, "increasing element counts (default 4,8,16,32,64)")->delimiter(',');
  c->add_option("--set", a->sets, "override a scalar key (solver.* replaces the tight default solver)")->take_all();
  c->add_option("--csv", a->csv, "also write the table as CSV");
  c->add_flag("--as-is", a->as_is, "use the case's own solver settings instead of the tight default");
  c->add_option("--reference", a->reference,
                "finest (default: errors against the finest level) or spectral (against the independent spectral "
                "reference, 40 modes unless --set beam.modes; consistent formulation)");
  c->add_flag("-q,--quiet", a->quiet, "no progress line on stderr");
  c->callback([a, &exit_code] { exit_code = converge(*a); });

  auto e = std::make_shared<ConvergeArgs>();
  CLI::App* s = app.add_subcommand(
      "estimate", "estimated time-integration and discretisation error of one run (extra runs at dt/2, dt/4 or "
                  "rtol/100, and at 2n, 4n)");
  s->add_option("case", e->case_path, "case file (JSON)")->required();
  s->add_option("--set", e->sets, "override a scalar key")->take_all();
  s->add_flag("-q,--quiet", e->quiet, "no progress line on stderr");
  s->callback([e, &exit_code] { exit_code = estimate(e->case_path, e->sets, e->quiet); });
}

}  // namespace slidelink::app
