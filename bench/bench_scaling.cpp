// Cost scaling: CPU time per simulated second against the number of elements
// (4..256) and against the simulated duration, with the fitted exponents.
// Usage: bench_scaling [CASE] [--method NAME (default: the default solver)] [--repeat N]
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
// Median CPU ms of `repeat` runs.
double time_run(const slidelink::Model& m, int repeat, long* steps) {
  std::vector<double> t;
  for (int k = 0; k < repeat; ++k) {
    const double t0 = slidelink::cpu_ms();
    const slidelink::RunResult r = slidelink::simulate(m, m.output_interval, {});
    t.push_back(slidelink::cpu_ms() - t0);
    *steps = r.stats.steps;
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = "cases/fig07_deploy_rotate.json", method;  // empty: the model's default solver
  int repeat = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--method" && i + 1 < argc) method = argv[++i];
    else if (a == "--repeat" && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else path = a;
  }
  const std::vector<std::string> how = method.empty() ? std::vector<std::string>{} : std::vector<std::string>{"solver.method=" + method};
  std::printf("# %s, %s, consistent formulation\n", path.c_str(),
              slidelink::to_string(slidelink::load_case(path, how).solver.method));
  std::printf("%6s %10s %10s %12s\n", "n", "steps", "cpu_ms", "ms_per_sim_s");
  std::vector<double> ns, costs;
  for (int n = 4; n <= 256; n *= 2) {
    auto sets = how;
    sets.insert(sets.end(), {"beam.elements=" + std::to_string(n), "formulation=consistent"});
    const slidelink::Model m = slidelink::load_case(path, sets);
    long steps = 0;
    const double ms = time_run(m, repeat, &steps);
    std::printf("%6d %10ld %10.3f %12.3f\n", n, steps, ms, ms / m.duration);
    ns.push_back(n);
    costs.push_back(ms / m.duration);
  }
  std::printf("exponent of CPU time per simulated second against n (4..256): %.3f\n", slidelink::fitted_order(ns, costs));
  std::vector<double> n4, n64;
  for (int k = 0; k < 4; ++k) n4.push_back(costs[k]);
  std::printf("exponent for n = 4..32: %.3f, n = 32..256: %.3f\n",
              slidelink::fitted_order({4, 8, 16, 32}, n4),
              slidelink::fitted_order({32, 64, 128, 256}, {costs[3], costs[4], costs[5], costs[6]}));

  // Against duration: a held beam spinning steadily, 1 to 16 s.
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
