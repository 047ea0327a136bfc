#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <fstream>
#include <doctest/doctest.h>

#include "tests/support.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>


namespace slidelink::test {

Trace run_trace(const Model& m, double interval, bool energy) {
  Trace tr;
  tr.result = simulate(m, interval > 0 ? interval : m.output_interval, [&](const Sample& s) {
    tr.t.push_back(s.t);
    tr.tip.push_back(s.tip_deflection);
    tr.L.push_back(s.kin->L.q);
    if (energy) tr.energy.push_back(s.elastic_energy);
  });
  return tr;
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

nlohmann::json read_case(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::string repo_path(const std::string& rel) { return std::string(SLIDELINK_SOURCE_DIR) + "/" + rel; }

}  // namespace slidelink::test
