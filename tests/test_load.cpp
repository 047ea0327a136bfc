// The case-file contract (docs/case-format.md): every key accepted as written,
// every error names the key's JSON path.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "tests/support.hpp"

using namespace slidelink;
using nlohmann::json;

namespace {
// The LoadError path for a case with `edit` applied (empty when it loads).
std::string error_path(const std::function<void(json&)>& edit) {
  json j = test::paper_case();
  edit(j);
  try {
    model_from_json(j);
  } catch (const LoadError& e) {
    CHECK(std::string(e.what()).find(e.path()) != std::string::npos);
    return e.path().empty() ? "(file)" : e.path();
  }
  return "";
}
}  // namespace

TEST_CASE("the contract's example case loads with every key as written") {
  const json j = json::parse(R"({
    "name": "fig04_deploy", "description": "Deploying beam",
    "beam": {"length": 3.6, "mass_per_length": 4.015, "EI": 756.65, "elements": 4, "end_mass": 0.0},
    "hub": {"length": 0.2, "mass": 5.0, "inertia": 0.5},
    "arm": {"shoulder_length": 1.0, "shoulder_mass": 0.0, "shoulder_inertia": 0.0},
    "joints": {"theta1": {"profile": "hold", "start": 0.0}, "theta2": {"profile": "hold", "start": 0.0},
               "slide": {"profile": "constant_rate", "start": 1.8, "rate": 0.3}},
    "initial": {"tip_deflection": -0.005}, "gravity": [0.0, 0.0], "formulation": "paper",
    "duration": 4.0, "output": {"interval": 0.005},
    "solver": {"method": "dopri5", "dt": 0.001, "rtol": 1e-6, "atol": 1e-9}})");
  const Model m = model_from_json(j);
  CHECK(m.name == "fig04_deploy");
  CHECK(m.beam.elements == 4);
  CHECK(m.element_length == doctest::Approx(0.9));
  CHECK(m.formulation == Formulation::paper);
  CHECK(m.solver.method == Method::dopri5);
  CHECK(m.output_interval == 0.005);
  CHECK(m.hub.mass == 5.0);
  // Defaults: formulation consistent, interval 0.01, end mass 0.
  json k = j;
  k.erase("formulation");
  k["output"].erase("interval");
  k["beam"].erase("end_mass");
  const Model d = model_from_json(k);
  CHECK(d.formulation == Formulation::consistent);
  CHECK(d.output_interval == 0.01);
  CHECK(d.beam.end_mass == 0.0);
}

TEST_CASE("every contract error names the offending key") {
  CHECK(error_path([](json& j) { j["beam"]["lenght"] = 3.6; }) == "beam.lenght");
  CHECK(error_path([](json& j) { j["solver"] = {{"methd", "dopri5"}}; }) == "solver.methd");
  CHECK(error_path([](json& j) { j["extra"] = 1; }) == "extra");
  CHECK(error_path([](json& j) { j["beam"]["elements"] = "4"; }) == "beam.elements");
  CHECK(error_path([](json& j) { j["beam"]["elements"] = 2.5; }) == "beam.elements");
  CHECK(error_path([](json& j) { j["beam"]["elements"] = 0; }) == "beam.elements");
  CHECK(error_path([](json& j) { j["beam"]["length"] = -3.6; }) == "beam.length");
  CHECK(error_path([](json& j) { j["beam"]["EI"] = 0; }) == "beam.EI");
  CHECK(error_path([](json& j) { j["hub"]["length"] = -0.1; }) == "hub.length");
  CHECK(error_path([](json& j) { j["beam"]["end_mass"] = -1; }) == "beam.end_mass");
  CHECK(error_path([](json& j) { j["beam"].erase("EI"); }) == "beam.EI");
  CHECK(error_path([](json& j) { j["formulation"] = "papr"; }) == "formulation");
  CHECK(error_path([](json& j) { j["duration"] = 0; }) == "duration");
  CHECK(error_path([](json& j) { j["gravity"] = {0, 0, 0}; }) == "gravity");
  CHECK(error_path([](json& j) { j["joints"]["slide"]["profile"] = "linear"; }) == "joints.slide.profile");
  CHECK(error_path([](json& j) { j["joints"]["slide"]["rat"] = 0.3; }) == "joints.slide.rat");
  CHECK(error_path([](json& j) { j["joints"]["theta1"] = {{"profile", "cycloidal"}, {"start", 0}, {"delta", 1}}; }) ==
        "joints.theta1.time");
  // Free length leaving (0, L_t) during the run.
  CHECK(error_path([](json& j) { j["joints"]["slide"]["rate"] = 0.5; }) == "joints.slide");   // 3.8 m at t = 4
  CHECK(error_path([](json& j) { j["joints"]["slide"]["rate"] = -0.5; }) == "joints.slide");  // -0.2 m
  CHECK(error_path([](json& j) { j["joints"]["slide"]["start"] = 0.0; }) == "joints.slide");
  CHECK(error_path([](json& j) { j["joints"]["slide"] = {{"profile", "force"}}; }) == "joints.slide.start");
  CHECK(error_path([](json& j) { j["joints"]["slide"] = {{"profile", "torque"}, {"start", 2.0}, {"constant", 0.0}}; }) ==
        "joints.slide.profile");
  // A force-driven slide: only its start is checked at load, its range as it runs.
  CHECK(error_path([](json& j) { j["joints"]["slide"] = {{"profile", "force"}, {"start", 1.8}, {"rate", 5.0}, {"constant", 0.0}}; }) == "");
  CHECK(error_path([](json& j) { j["joints"]["slide"] = {{"profile", "force"}, {"start", 3.7}, {"constant", 0.0}}; }) == "joints.slide");
  CHECK(error_path([](json& j) { j["solver"] = {{"rho_inf", 1.5}}; }) == "solver.rho_inf");
  CHECK(error_path([](json& j) { (void)j; }) == "");
}

TEST_CASE("--set overrides scalars by dotted path, creating optional objects") {
  json j = test::paper_case();
  apply_overrides(j, {"beam.elements=16", "formulation=consistent", "solver.method=dopri5", "beam.end_mass=2"});
  const Model m = model_from_json(j);
  CHECK(m.beam.elements == 16);
  CHECK(m.formulation == Formulation::consistent);
  CHECK(m.solver.method == Method::dopri5);
  CHECK(m.beam.end_mass == 2.0);
  json k = test::paper_case();
  CHECK_THROWS_AS(apply_overrides(k, {"beam=3"}), LoadError);
  CHECK_THROWS_AS(apply_overrides(k, {"novalue"}), LoadError);
  apply_overrides(k, {"beam.lenght=3"});
  CHECK_THROWS_WITH_AS(model_from_json(k), "beam.lenght: unknown key", LoadError);
  // A required key misspelt is reported as the misspelling, with the key it was meant to be.
  json t = test::paper_case();
  t["beam"].erase("length");
  t["beam"]["lenght"] = 3.6;
  CHECK_THROWS_WITH_AS(model_from_json(t), "beam.lenght: unknown key (did you mean \"length\"?)", LoadError);
  t["beam"].erase("lenght");
  CHECK_THROWS_WITH_AS(model_from_json(t), "beam.length: required key is missing", LoadError);
  json e = test::paper_case();
  e["beam"].erase("EI");
  e["beam"]["EJ"] = 756.65;
  CHECK_THROWS_WITH_AS(model_from_json(e), "beam.EJ: unknown key (did you mean \"EI\"?)", LoadError);
}

TEST_CASE("malformed JSON and unreadable files fail at load") {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string bad = (dir / "slidelink_bad.json").string();
  std::ofstream(bad) << "{ \"beam\": ";
  CHECK_THROWS_AS(load_case(bad), LoadError);
  CHECK_THROWS_AS(load_case((dir / "does_not_exist.json").string()), LoadError);
  std::filesystem::remove(bad);
}

TEST_CASE("every shipped case loads with the values its file holds") {
  // Each case's own keys against the compiled Model, the defaults where it
  // leaves them out, and --set formulation=consistent changing only that.
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::repo_path("cases")))
    if (e.path().extension() == ".json") {
      INFO(e.path().string());
      std::ifstream in(e.path());
      const json j = json::parse(in);
      const Model m = load_case(e.path().string());
      CHECK(m.name == j.value("name", e.path().stem().string()));
      CHECK(m.beam.length == j["beam"]["length"].get<double>());
      CHECK(m.beam.mass_per_length == j["beam"]["mass_per_length"].get<double>());
      CHECK(m.beam.EI == j["beam"]["EI"].get<double>());
      CHECK(m.beam.elements == j["beam"]["elements"].get<int>());
      CHECK(m.beam.end_mass == j["beam"].value("end_mass", 0.0));
      CHECK(m.hub.length == j["hub"]["length"].get<double>());
      CHECK(m.arm.shoulder_length == j["arm"].value("shoulder_length", 0.0));
      CHECK(m.slide.start == j["joints"]["slide"]["start"].get<double>());
      CHECK(m.duration == j["duration"].get<double>());
      CHECK(m.output_interval == (j.contains("output") ? j["output"].value("interval", 0.01) : 0.01));
      CHECK(m.initial_tip_deflection == (j.contains("initial") ? j["initial"].value("tip_deflection", 0.0) : 0.0));
      const json g = j.value("gravity", json::array({0.0, 0.0}));
      CHECK(m.gravity.x() == g[0].get<double>());
      CHECK(m.gravity.y() == g[1].get<double>());
      CHECK(std::string(to_string(m.formulation)) == j.value("formulation", "consistent"));
      const json sv = j.value("solver", json::object());
      CHECK(std::string(to_string(m.solver.method)) == sv.value("method", "radau9"));
      CHECK(m.solver.rtol == sv.value("rtol", 1e-6));
      CHECK(m.element_length == doctest::Approx(m.beam.length / m.beam.elements).epsilon(1e-15));
      CHECK(m.dofs == 2 * (m.beam.elements + 1));
      const Model c = load_case(e.path().string(), {"formulation=consistent"});
      CHECK(c.formulation == Formulation::consistent);
      CHECK(c.beam.length == m.beam.length);
      CHECK(c.duration == m.duration);
      CHECK(c.mesh_events == m.mesh_events);
      ++n;
    }
  CHECK(n == 13);
}
