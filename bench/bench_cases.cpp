// CPU time per paper case: median of repeated runs, per formulation and
// integrator. Usage: bench_cases [CASES_DIR | CASE.json] [--repeat N]
//   [--method M]... [--set key=value]...  (default: the three core methods)
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "core/convergence.hpp"
#include "core/load.hpp"
#include "core/simulate.hpp"

int main(int argc, char** argv) {
  std::string dir = "cases";
  int repeat = 21;
  std::vector<std::string> methods, sets;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (a == "--method" && i + 1 < argc) methods.push_back(argv[++i]);
    else if (a == "--set" && i + 1 < argc) sets.push_back(argv[++i]);
    else dir = a;
  }
  if (methods.empty()) methods = {"generalized_alpha", "dopri5", "radau5", "radau9"};
  std::vector<std::filesystem::path> cases;
  if (std::filesystem::is_regular_file(dir)) cases.push_back(dir);
  else
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".json") cases.push_back(e.path());
  std::sort(cases.begin(), cases.end());

  std::printf("%-32s %-11s %-18s %8s %8s %10s %10s\n", "case", "formulation", "method", "steps",
              "rejected", "median_ms", "us/step");
  for (const auto& p : cases)
    for (const char* form : {"paper", "consistent"})
      for (const std::string& method : methods) {
        std::vector<std::string> over = {std::string("formulation=") + form, "solver.method=" + method};
        over.insert(over.end(), sets.begin(), sets.end());
        const slidelink::Model m = slidelink::load_case(p.string(), over);
        std::vector<double> t;
        slidelink::RunResult r;
        double sink = 0;
        for (int k = 0; k < (method == "generalized_alpha" ? repeat : std::max(3, repeat / 5)); ++k) {
          const double t0 = slidelink::cpu_ms();
          // Same work as `slidelink run` minus formatting: the tip at every output time.
          r = slidelink::simulate(m, m.output_interval,
                                  [&](const slidelink::Sample& s) { sink += s.tip_deflection; });
          t.push_back(slidelink::cpu_ms() - t0);
        }
        std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
        const double med = t[t.size() / 2];
        std::printf("%-32s %-11s %-18s %8ld %8ld %10.3f %10.3f%s\n", m.name.c_str(), form, method.c_str(),
                    r.stats.steps, r.stats.rejected, med, 1e3 * med / std::max(1L, r.stats.steps),
                    r.ok ? "" : "  FAILED");
        if (sink == 12345.678) std::puts("");  // keeps the observer's work alive
      }
  return 0;
}
