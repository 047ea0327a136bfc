// Cost scaling: CPU time per simulated second against the number of elements
// (4..256) and against the simulated duration, with the fitted exponents.
// Usage: bench_scaling [CASE] [--method NAME (default: the default solver)] [--repeat N] [--rtol R] [--set K=V]...
//        bench_scaling [CASE] --error E [--method NAME]... [--max-n N (default 32)] [--repeat N] [--set K=V]...
// The second form compares at equal accuracy instead of equal tolerance: for
// each n, the CPU time at which a method's time-integration error in the tip
// deflection (max over the run, against radau9 at a tight rtol at the same n)
// reaches E of peak, interpolated log-log between rtols a decade apart
// (1e-2 .. 1e-11; the reference at rtol 1e-5 E, within [1e-12, 1e-8]).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "core/convergence.hpp"
#include "core/load.hpp"
#include "core/simulate.hpp"

namespace {
double median(std::vector<double> t) {
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

// Median CPU ms of `repeat` runs.
double time_run(const slidelink::Model& m, int repeat, long* steps) {
  std::vector<double> t;
  for (int k = 0; k < repeat; ++k) {
    const double t0 = slidelink::cpu_ms();
    const slidelink::RunResult r = slidelink::simulate(m, m.output_interval, {});
    t.push_back(slidelink::cpu_ms() - t0);
    *steps = r.stats.steps;
  }
  return median(t);
}

// The equal-error form (see the top): one table row per n, one column per method.
int equal_error(const std::string& path, std::vector<std::string> methods, double target, int max_n, int repeat,
                const std::vector<std::string>& extra) {
  using namespace slidelink;
  if (methods.empty()) methods = {"radau9", "radau5"};
  std::printf("# %s, consistent formulation: CPU ms to a time-integration error of %.1e of peak\n", path.c_str(),
              target);
  std::printf("%6s", "n");
  for (const auto& me : methods) std::printf(" %14s %8s", (me + "_ms").c_str(), "rtol");
  std::printf("\n");
  std::vector<double> ns;
  std::vector<std::vector<double>> costs(methods.size());
  for (int n = 4; n <= max_n; n *= 2) {
    std::vector<std::string> base = extra;
    base.insert(base.end(), {"beam.elements=" + std::to_string(n), "formulation=consistent"});
    // Five decades below the target: radau9's error is ~0.1-5 rtol here.
    const double ref_rtol = std::clamp(1e-5 * target, 1e-12, 1e-8);
    std::vector<std::string> ref_sets = base;
    ref_sets.insert(ref_sets.end(), {"solver.method=radau9", setting("solver.rtol", ref_rtol),
                                     setting("solver.atol", 1e-3 * ref_rtol)});
    const Model ref_m = load_case(path, ref_sets);
    const TipTrace ref = tip_trace(ref_m, ref_m.output_interval);
    const double peak = ref.peak();
    std::printf("%6d", n);
    bool all = true;
    for (size_t k = 0; k < methods.size(); ++k) {
      double e_prev = 0.0, c_prev = 0.0, r_prev = 0.0, at = -1.0, r_at = 0.0;
      for (double rtol = 1e-2; rtol >= 1e-11 && at < 0.0; rtol /= 10.0) {
        auto sets = base;
        sets.push_back("solver.method=" + methods[k]);
        sets.push_back(setting("solver.rtol", rtol));
        sets.push_back(setting("solver.atol", 1e-3 * rtol));
        const Model m = load_case(path, sets);
        std::vector<double> t;
        TipTrace tr;
        for (int r = 0; r < repeat; ++r) {
          tr = tip_trace(m, m.output_interval);
          t.push_back(tr.cpu_ms);
        }
        const double c = median(t), e = error_metrics(tr.tip, ref.tip).max_abs / peak;
        if (!tr.result.ok) break;
        if (e <= target) {
          if (e_prev > target) {  // log-log between the two rtols that bracket the target
            const double w = std::log(target / e_prev) / std::log(e / e_prev);
            at = std::exp(std::log(c_prev) + w * std::log(c / c_prev));
            r_at = std::exp(std::log(r_prev) + w * std::log(rtol / r_prev));
          } else {
            at = c, r_at = rtol;  // already below at the loosest rtol
          }
        }
        e_prev = e, c_prev = c, r_prev = rtol;
      }
      std::printf(" %14.2f %8.1e", at, r_at);
      costs[k].push_back(at);
      all = all && at > 0.0;
    }
    std::printf("\n");
    std::fflush(stdout);
    ns.push_back(n);
    if (!all) break;
  }
  for (size_t k = 0; k < methods.size(); ++k)
    if (costs[k].size() == ns.size() && ns.size() >= 2)
      std::printf("exponent of CPU time at equal error against n (4..%d), %s: %.3f\n", static_cast<int>(ns.back()),
                  methods[k].c_str(), fitted_order(ns, costs[k]));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = "cases/fig07_deploy_rotate.json", method;  // empty: the model's default solver
  std::vector<std::string> methods;  // --method, repeatable in the equal-error form
  std::vector<std::string> extra;    // --set overrides, before the sweep's own
  int repeat = 5, max_n = 32;
  double error = 0.0, rtol = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--method" && i + 1 < argc) method = argv[++i], methods.push_back(method);
    else if (a == "--repeat" && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (a == "--error" && i + 1 < argc) error = std::atof(argv[++i]);
    else if (a == "--rtol" && i + 1 < argc) rtol = std::atof(argv[++i]);
    else if (a == "--max-n" && i + 1 < argc) max_n = std::atoi(argv[++i]);
    else if (a == "--set" && i + 1 < argc) extra.push_back(argv[++i]);
    else path = a;
  }
  if (error > 0.0) return equal_error(path, methods, error, max_n, repeat, extra);
  std::vector<std::string> how = extra;
  if (!method.empty()) how.push_back("solver.method=" + method);
  if (rtol > 0.0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "solver.rtol=%.17g", rtol);
    how.push_back(buf);
    std::snprintf(buf, sizeof buf, "solver.atol=%.17g", 1e-3 * rtol);  // as everywhere: atol = 1e-3 rtol
    how.push_back(buf);
  }
  const slidelink::Model as_given = slidelink::load_case(path, how);  // the case with --method, --rtol, --set
  std::printf("# %s, %s, consistent formulation\n", path.c_str(), slidelink::to_string(as_given.solver.method));
  std::printf("%6s %10s %10s %12s %10s\n", "n", "steps", "cpu_ms", "ms_per_sim_s", "us_per_step");
  std::vector<double> ns, costs, per_step;
  for (int n = 4; n <= 256; n *= 2) {
    auto sets = how;
    sets.insert(sets.end(), {"beam.elements=" + std::to_string(n), "formulation=consistent"});
    const slidelink::Model m = slidelink::load_case(path, sets);
    long steps = 0;
    const double ms = time_run(m, repeat, &steps);
    std::printf("%6d %10ld %10.3f %12.3f %10.3f\n", n, steps, ms, ms / m.duration, 1e3 * ms / steps);
    ns.push_back(n);
    costs.push_back(ms / m.duration);
    per_step.push_back(ms / steps);
  }
  std::printf("exponent of CPU time per simulated second against n (4..256): %.3f\n", slidelink::fitted_order(ns, costs));
  std::printf("exponent of CPU time per step against n (4..256): %.3f\n", slidelink::fitted_order(ns, per_step));
  std::vector<double> n4, n64;
  for (int k = 0; k < 4; ++k) n4.push_back(costs[k]);
  std::printf("exponent for n = 4..32: %.3f, n = 32..256: %.3f\n",
              slidelink::fitted_order({4, 8, 16, 32}, n4),
              slidelink::fitted_order({32, 64, 128, 256}, {costs[3], costs[4], costs[5], costs[6]}));

  // Against duration: the case's beam held at its start length, spinning as the case says, 1 to 16 s.
  // Only for a case whose slide is a constant rate (the other profiles have their own timing).
  if (as_given.slide.kind != slidelink::ProfileKind::constant_rate) {
    std::printf("\n(no duration sweep: the slide of %s is not a constant rate)\n", path.c_str());
    return 0;
  }
  std::printf("\n%8s %10s %10s\n", "T_s", "steps", "cpu_ms");
  std::vector<double> Ts, ts;
  for (double T : {1.0, 2.0, 4.0, 8.0, 16.0}) {
    auto sets = how;
    sets.insert(sets.end(), {"duration=" + std::to_string(T), "joints.slide.rate=0", "formulation=consistent",
                             "beam.elements=16"});
    const slidelink::Model m = slidelink::load_case(path, sets);
    long steps = 0;
    const double ms = time_run(m, repeat, &steps);
    std::printf("%8.1f %10ld %10.3f\n", T, steps, ms);
    Ts.push_back(T);
    ts.push_back(ms);
  }
  std::printf("exponent of CPU time against simulated duration (n = 16): %.3f\n", slidelink::fitted_order(Ts, ts));
  return 0;
}
