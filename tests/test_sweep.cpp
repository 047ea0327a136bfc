// Sweep files (sweep/spec.hpp): expansion, validation before any run, the
// run's summary figures (sweep/result.hpp) against closed forms. The commands
// themselves, with worker processes, GNU parallel and Slurm: tests/sweep/.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/atomic_file.hpp"
#include "core/csv.hpp"
#include "support.hpp"
#include "sweep/result.hpp"
#include "sweep/spec.hpp"

using nlohmann::json;
using namespace slidelink;
using namespace slidelink::sweep;

namespace {

json grid_spec() {
  json s;
  s["base"] = test::paper_case();
  s["axes"] = json::parse(R"([{"key": "joints.slide.rate", "values": [0.1, 0.2, 0.3]},
                              {"key": "beam.end_mass", "from": 0, "to": 3, "count": 4}])");
  return s;
}

// The message of the SpecError that f throws, or "" if it throws none.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const SpecError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("sweep: a 3 x 4 grid has 12 validated runs, the last axis fastest, each case with its values") {
  const Plan p = expand(grid_spec(), "", "t");
  REQUIRE(p.runs.size() == 12);
  REQUIRE(p.axes.size() == 2);
  CHECK(p.axes[1].values == std::vector<json>{0, 1, 2, 3});  // integral range points are integers
  for (int i = 0; i < 12; ++i) {
    const Run& r = p.runs[static_cast<std::size_t>(i)];
    CHECK(r.index == i);
    const double rates[] = {0.1, 0.2, 0.3};
    CHECK(r.values[0] == rates[i / 4]);
    CHECK(r.case_json["joints"]["slide"]["rate"] == r.values[0]);
    CHECK(r.case_json["beam"]["end_mass"] == i % 4);
    CHECK(r.case_json["name"] == "t");
    CHECK(r.id == case_hash(r.case_json));
    CHECK(r.id.size() == 16);
  }
  CHECK(p.runs[5].values[0] == 0.2);
  // Distinct cases, distinct ids; the same sweep, the same ids (what resuming relies on).
  const Plan again = expand(grid_spec(), "", "t");
  for (std::size_t i = 0; i < 12; ++i) {
    CHECK(again.runs[i].id == p.runs[i].id);
    for (std::size_t j = 0; j < i; ++j) CHECK(p.runs[i].id != p.runs[j].id);
  }
}

TEST_CASE("sweep: ranges are rounded to 12 digits, log ranges in ratio, zip pairs axes one to one") {
  CHECK(range_values(0.1, 0.5, 5, false) == std::vector<json>{0.1, 0.2, 0.3, 0.4, 0.5});
  CHECK(range_values(4, 64, 5, true) == std::vector<json>{4, 8, 16, 32, 64});
  CHECK(range_values(1e-6, 1e-3, 4, true) == std::vector<json>{1e-6, 1e-5, 1e-4, 1e-3});
  CHECK(range_values(2.5, 7, 1, false) == std::vector<json>{2.5});
  json s = grid_spec();
  s["combine"] = "zip";
  s["axes"][1] = json::parse(R"({"key": "beam.end_mass", "values": [0, 1, 2]})");
  const Plan z = expand(s, "", "t");
  REQUIRE(z.runs.size() == 3);
  CHECK(z.runs[2].values == std::vector<json>{0.3, 2});
  s["axes"][1]["values"] = {0, 1};
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "axes.1: has 2 values, axis 0 3"));
}

TEST_CASE("sweep: one bad combination fails the whole sweep before any run, naming the run, its values and the key") {
  json s = grid_spec();
  // 0.5 m/s for 4 s from 1.8 m: the free length passes L_t = 3.6 m.
  s["axes"][0]["values"] = {0.1, 0.5};
  const std::string e = error_of([&] { expand(s, "", "t"); });
  CHECK(has(e, "run 4 of 8 (joints.slide.rate=0.5, beam.end_mass=0): joints.slide"));
  // A key the case format does not have, a value of the wrong type, a bad range.
  s = grid_spec();
  s["axes"][1]["key"] = "beam.end_mas";
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "beam.end_mas"));
  s = grid_spec();
  s["axes"][0]["values"] = {0.1, "fast"};
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "joints.slide.rate=fast"));
  s = grid_spec();
  s["axes"][1]["scale"] = "log";
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "axes.1.scale: \"log\" needs from > 0"));
  s = grid_spec();
  s["axes"][0]["values"] = {0.1, 0.1};
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "axes.0.values.1"));
  s = grid_spec();
  s["axis"] = s["axes"];
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "axis: unknown key"));
  s = grid_spec();
  s["axes"][1]["count"] = 2.5;
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "axes.1.count"));
  s = grid_spec();
  s["axes"][1] = json::parse(R"({"key": "beam.elements", "from": 2, "to": 3, "count": 3})");  // 2.5 elements
  CHECK(has(error_of([&] { expand(s, "", "t"); }), "beam.elements=2.5): beam.elements"));
}

TEST_CASE("sweep: --set changes the base case or the sweep file") {
  const Plan p = expand(grid_spec(), "", "t", {"beam.elements=8", "base.formulation=consistent"});
  CHECK(p.runs[0].case_json["beam"]["elements"] == 8);
  CHECK(p.runs[11].case_json["formulation"] == "consistent");
  CHECK(p.runs[0].id != expand(grid_spec(), "", "t").runs[0].id);
  const Plan q = expand(grid_spec(), "", "t", {"axes.0.values=[0.15,0.25]", "axes.1.count=2", "error_estimate=true"});
  CHECK(q.runs.size() == 4);
  CHECK(q.runs[3].values == std::vector<json>{0.25, 3});
  CHECK(q.error_estimate);
  CHECK(has(error_of([&] { expand(grid_spec(), "", "t", {"beam.end_mass=1"}); }), "axes.1.key: \"beam.end_mass\" is set by --set too"));
  CHECK(has(error_of([&] { expand(grid_spec(), "", "t", {"axes.5.count=2"}); }), "axes.5.count: the sweep file has no axis 5"));
  CHECK(has(error_of([&] { expand(grid_spec(), "", "t", {"beam.EI=-1"}); }), "beam.EI"));
}

TEST_CASE("sweep: a base case by path, relative to the sweep file") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("sweep_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "cases");
  std::filesystem::copy_file(SLIDELINK_SOURCE_DIR "/cases/fig07_deploy_rotate.json", dir / "cases/fig07.json");
  json s = grid_spec();
  s["base"] = "cases/fig07.json";
  write_file_atomic((dir / "study.json").string(), s.dump());
  const Plan p = load_plan((dir / "study.json").string());
  CHECK(p.runs.size() == 12);
  CHECK(p.name == "fig07_deploy_rotate");  // the case's own name
  CHECK(p.runs[0].case_json["joints"]["theta2"]["rate"] == 0.1);  // from the file
  s["base"] = "cases/missing.json";
  write_file_atomic((dir / "study.json").string(), s.dump());
  CHECK(has(error_of([&] { load_plan((dir / "study.json").string()); }), "base: cannot read"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("sweep: motion end, peak, RMS and residual amplitude against closed forms") {
  // fig10: cycloidal joints over 4 s from t = 0 (cases/fig10_config1_forward.json).
  const json c = test::read_case(SLIDELINK_SOURCE_DIR "/cases/fig10_config1_forward.json");
  const double T = c["joints"]["theta1"]["time"].get<double>() + c["joints"]["theta1"].value("begin", 0.0);
  CHECK(motion_end(test::model_of(c)) == doctest::Approx(T));
  CHECK(std::isinf(motion_end(test::model_of(test::paper_case()))));  // deploying at a constant rate to the end
  CHECK(motion_end(test::model_of(test::held_case(2.0))) == 0.0);
  // u = 0.1 + A sin(w t) (+ a decaying start before t_stop), sampled finely.
  Metrics m;
  m.t_stop = 2.0;
  const double A = 0.02, w = 2 * M_PI * 3.0, dt = 1e-4;
  for (int k = 0; k <= 40000; ++k) {
    const double t = k * dt;
    const double u = k < 20000 ? 0.5 * std::sin(w * t) : 0.1 + A * std::sin(w * t);
    m.add(t, u, -3.0 * u, 2 * u, NAN, -u);
  }
  m.finish();
  CHECK(m.peak_tip == doctest::Approx(0.5).epsilon(1e-5));
  CHECK(m.residual == doctest::Approx(A).epsilon(1e-5));  // half the peak-to-peak: the offset does not count
  // RMS over [0, 4]: half the time at 0.5 / sqrt 2, half at sqrt(0.1^2 + A^2 / 2).
  CHECK(m.rms_tip == doctest::Approx(std::sqrt(0.5 * 0.125 + 0.5 * (0.01 + A * A / 2))).epsilon(1e-5));
  CHECK(m.peak_moment == doctest::Approx(1.5).epsilon(1e-5));
  CHECK(m.peak_torque1 == doctest::Approx(1.0).epsilon(1e-5));
  CHECK(std::isnan(m.peak_torque2));  // not computed stays not computed
  CHECK(m.peak_slide_force == doctest::Approx(0.5).epsilon(1e-5));
  Metrics never;  // the motion never ends: no residual amplitude
  never.add(0, 1, 0, 0, 0, 0), never.add(1, -1, 0, 0, 0, 0), never.finish();
  CHECK(std::isnan(never.residual));
}

TEST_CASE("sweep: a result file round-trips, the summary marks runs without one as missing") {
  const std::string dir = (std::filesystem::temp_directory_path() / ("sweep_sum_" + std::to_string(::getpid()))).string();
  json s = grid_spec();
  s["axes"][0]["values"] = {0.1, 0.2};
  s["axes"][1]["count"] = 2;
  const Plan p = expand(s, "", "t");
  write_plan(dir, p);
  const Plan back = read_plan(dir);
  REQUIRE(back.runs.size() == 4);
  CHECK(back.runs[3].values == p.runs[3].values);
  CHECK(read_index(dir) == std::vector<std::string>{p.runs[0].id, p.runs[1].id, p.runs[2].id, p.runs[3].id});
  Result r;
  r.id = p.runs[1].id, r.status = "ok", r.t_end = 4, r.cpu_s = 0.5, r.steps = 10;
  r.metrics.peak_tip = 0.01, r.metrics.rms_tip = 0.005, r.metrics.peak_torque2 = NAN;
  r.cause = "warning: a, \"quoted\"";
  write_file_atomic(run_dir(dir, r.id) + "/trace.csv", "t\n0\n");
  r.trace_bytes = 4;
  write_file_atomic(run_dir(dir, r.id) + "/result.json", to_json(r).dump());
  const std::optional<Result> got = complete_result(dir, r.id, false);
  REQUIRE(got);
  CHECK(got->metrics.peak_tip == 0.01);
  CHECK(std::isnan(got->metrics.peak_torque2));
  CHECK(std::isinf(got->metrics.t_stop));
  CHECK_FALSE(complete_result(dir, r.id, true));  // an estimate asked for and not there
  write_file_atomic(run_dir(dir, r.id) + "/trace.csv", "t\n");  // a trace of another size: not complete
  CHECK_FALSE(complete_result(dir, r.id, false));
  write_file_atomic(run_dir(dir, r.id) + "/trace.csv", "t\n0\n");
  const Summary sum = build_summary(dir, p);
  CHECK(sum.ok == 1);
  CHECK(sum.missing == 3);
  std::istringstream lines(sum.csv);
  std::string header, line;
  std::getline(lines, header);
  CHECK(header.rfind("index,run,joints.slide.rate,beam.end_mass,status,exit_code,cause,t_end_s,peak_abs_tip_m,", 0) == 0);
  const auto fields = [](const std::string& l) {  // commas outside quotes + 1
    int n = 1;
    bool q = false;
    for (char c : l) q = c == '"' ? !q : q, n += !q && c == ',';
    return n;
  };
  for (int i = 0; i < 4; ++i) {
    std::getline(lines, line);
    CHECK(fields(line) == fields(header));
    CHECK(has(line, i == 1 ? ",ok,0,\"warning: a, \"\"quoted\"\"\",4,0.01,0.005,,,0," : ",missing,"));
  }
  std::filesystem::remove_all(dir);
}
