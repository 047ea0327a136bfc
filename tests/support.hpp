#pragma once
// Helpers shared by the core tests: cases built in code, traces collected.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/load.hpp"
#include "core/simulate.hpp"

namespace slidelink::test {

// The paper's beam, hub fixed, deploying at 0.3 m/s from 1.8 m (fig04).
inline nlohmann::json paper_case() {
  return nlohmann::json::parse(R"({
    "name": "t", "beam": {"length": 3.6, "mass_per_length": 4.015, "EI": 756.65, "elements": 4},
    "hub": {"length": 0.2}, "arm": {"shoulder_length": 1.0},
    "joints": {"slide": {"profile": "constant_rate", "start": 1.8, "rate": 0.3}},
    "initial": {"tip_deflection": -0.005}, "formulation": "paper", "duration": 4.0,
    "output": {"interval": 0.005}})");
}

// The same beam held at free length L (no sliding).
inline nlohmann::json held_case(double L) {
  nlohmann::json j = paper_case();
  j["joints"]["slide"] = {{"profile", "hold"}, {"start", L}};
  return j;
}

// A case file's JSON (for variants --set cannot express, such as gravity).
nlohmann::json read_case(const std::string& path);

inline Model model_of(nlohmann::json j, const std::vector<std::string>& sets = {}) {
  apply_overrides(j, sets);
  return model_from_json(j);
}

struct Trace {
  std::vector<double> t, tip, L, energy;
  RunResult result;
  double peak() const {
    double p = 0;
    for (double x : tip) p = std::max(p, std::abs(x));
    return p;
  }
};

Trace run_trace(const Model& m, double interval = -1.0, bool energy = false);

// max |a - b| over common samples.
double max_diff(const std::vector<double>& a, const std::vector<double>& b);

std::string repo_path(const std::string& rel);  // path inside the source tree

}  // namespace slidelink::test
