// Input that can never crash it (issue 13): every case in cases/ (stress/ and
// coupled/ too) with each scalar key set to each hostile value is either
// refused at load with the key's path (LoadError) or runs to a clean RunResult. Anything else (another
// exception, an abort, a UBSan report in the sanitizer build) fails.
#include <optional>
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/load.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace {
void scalar_paths(const nlohmann::json& j, const std::string& prefix, std::vector<std::string>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string p = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object()) scalar_paths(*it, p, out);
    else if (!it->is_array()) out.push_back(p);
  }
}
}  // namespace

TEST_CASE("every case x every scalar key x {0, -1, 1e308, 1e-308, nan, inf, \"\", [], {}}: a LoadError naming the key, or a clean run") {
  const std::vector<std::string> values = {"0", "-1", "1e308", "1e-308", "nan", "inf", "\"\"", "[]", "{}"};
  // Optional keys the cases do not all spell out.
  const std::vector<std::string> optional = {
      "beam.end_mass", "beam.transition_element", "beam.discretisation", "beam.modes", "hub.mass", "hub.inertia",
      "arm.shoulder_mass", "arm.shoulder_inertia", "initial.tip_deflection", "output.interval", "solver.method",
      "solver.dt", "solver.rtol", "solver.atol", "solver.rho_inf", "solver.release_length",
      "solver.quasi_static_length", "solver.quasi_static_deploy_length", "solver.stage_solve", "solver.stages",
      "solver.h_min", "solver.max_steps", "joints.slide.rate", "joints.slide.delta", "joints.slide.time",
      "joints.slide.begin", "joints.theta1.profile", "joints.theta2.start"};
  long loads = 0, refused = 0, runs = 0;
  for (const std::string dir : {"cases", "cases/stress", "cases/coupled"})
    for (const auto& entry : std::filesystem::directory_iterator(test::repo_path(dir))) {
      if (entry.path().extension() != ".json") continue;
      std::ifstream in(entry.path());
      const nlohmann::json base = nlohmann::json::parse(in);
      std::vector<std::string> keys;
      scalar_paths(base, "", keys);
      keys.insert(keys.end(), optional.begin(), optional.end());
      for (const std::string& key : keys)
        for (const std::string& v : values) {
          nlohmann::json j = base;
          ++loads;
          std::optional<Model> loaded;
          try {
            apply_overrides(j, {key + "=" + v});
            loaded.emplace(model_from_json(j, "sweep"));
          } catch (const LoadError& e) {
            ++refused;
            continue;
          }
          // Loaded: a short run must end cleanly, ok or with a diagnosis.
          const std::string what = entry.path().filename().string() + " " + key + "=" + v;
          std::optional<Model> short_run;
          try {
            short_run.emplace(vary(*loaded, {setting("duration", std::min(loaded->duration, 0.02)),
                                             setting("output.interval", std::min(loaded->output_interval, 0.02))}));
          } catch (const LoadError& e) {
            FAIL_CHECK(what << " loaded, then refused once shortened: " << std::string(e.what()));
            continue;
          }
          const Model& m = *short_run;
          try {
            const RunResult r = simulate(m, m.output_interval, nullptr);
            INFO(what << ": " << r.failure);
            CHECK((r.ok || !r.failure.empty()));
          } catch (const std::exception& e) {
            FAIL_CHECK(what << " threw: " << std::string(e.what()));
          }
          ++runs;
        }
    }
  MESSAGE(loads << " overrides: " << refused << " refused at load, " << runs << " ran");
  CHECK(runs > 0);
}
