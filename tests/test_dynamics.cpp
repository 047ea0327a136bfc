// Time histories: mesh convergence, the two integrators against each other on
// every paper case, determinism, and a step loop that never allocates.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>

#include "core/integrator.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace slidelink::test {
long allocation_count();
}

TEST_CASE("deploying and rotating beam: n = 4, 8, 16, 32 approach n = 64 monotonically (n=32 within 0.1% of peak)") {
  for (std::string form : {"paper", "consistent"}) {
    const Model ref_m = test::model_of(test::paper_case(),
                                       {"formulation=" + form, "beam.elements=64", "solver.method=generalized_alpha", "solver.dt=2e-4",
                                        "joints.theta2.profile=constant_rate", "joints.theta2.start=0",
                                        "joints.theta2.rate=0.1"});
    const test::Trace ref = test::run_trace(ref_m);
    REQUIRE(ref.result.ok);
    double prev = 1e9;
    for (int n : {4, 8, 16, 32}) {
      const Model m = test::model_of(test::paper_case(),
                                     {"formulation=" + form, "beam.elements=" + std::to_string(n),
                                      "solver.method=generalized_alpha", "solver.dt=2e-4", "joints.theta2.profile=constant_rate",
                                      "joints.theta2.start=0", "joints.theta2.rate=0.1"});
      const test::Trace tr = test::run_trace(m);
      REQUIRE(tr.result.ok);
      const double err = test::max_diff(tr.tip, ref.tip) / ref.peak();
      INFO(form << " n = " << n << ": max error / peak = " << err);
      CHECK(err < prev);
      prev = err;
    }
    CHECK(prev < 1e-3);
  }
}

TEST_CASE("generalized-alpha and dopri5 agree on every paper case") {
  // Tolerance on max |tip difference| / peak, measured with the default
  // quasi-static transition rule (eps < 0.05 l, 0.005 l while deploying):
  // 2.5e-3 (measured up to 3.6e-4: the generalized-alpha time error at
  // dt = 1e-4 right after a release), 7e-3 for constant-speed retraction
  // (measured 5.9e-3; a node enters the hub at full speed; 2% without the rule).
  namespace fs = std::filesystem;
  int cases = 0;
  for (const auto& e : fs::directory_iterator(test::repo_path("cases"))) {
    if (e.path().extension() != ".json") continue;
    const std::string name = e.path().stem().string();
    const bool retract_const = name == "fig05_retract" || name == "fig08_retract_rotate";
    const Model ga = load_case(e.path().string(), {"solver.method=generalized_alpha", "solver.dt=1e-4"});
    const Model dp = load_case(e.path().string(), {"solver.method=dopri5", "solver.rtol=1e-8", "solver.atol=1e-11"});
    const test::Trace a = test::run_trace(ga), b = test::run_trace(dp);
    REQUIRE(a.result.ok);
    REQUIRE(b.result.ok);
    REQUIRE(a.tip.size() == b.tip.size());
    const double rel = test::max_diff(a.tip, b.tip) / b.peak();
    INFO(name << ": max difference / peak = " << rel);
    CHECK(rel < (retract_const ? 7e-3 : 2.5e-3));
    ++cases;
  }
  CHECK(cases == 13);
}

TEST_CASE("generalized-alpha converges at second order in dt to the dopri5 reference (fig04, order in [1.7, 2.5])") {
  // dt = 5e-5 and 1.25e-5 are in the asymptotic range; at dt >= 1e-4 the stiff
  // transition element right after a release still dominates.
  const std::string path = test::repo_path("cases/fig04_deploy.json");
  const test::Trace ref = test::run_trace(load_case(path, {"solver.method=dopri5", "solver.rtol=1e-11", "solver.atol=1e-14"}));
  double e1 = test::max_diff(test::run_trace(load_case(path, {"solver.method=generalized_alpha", "solver.dt=5e-5"})).tip, ref.tip);
  double e2 = test::max_diff(test::run_trace(load_case(path, {"solver.method=generalized_alpha", "solver.dt=1.25e-5"})).tip, ref.tip);
  const double order = std::log(e1 / e2) / std::log(4.0);
  INFO("errors " << e1 << " -> " << e2 << ", observed order " << order);
  CHECK(order > 1.7);
  CHECK(order < 2.5);
}

TEST_CASE("determinism: two runs give bit-identical traces") {
  for (std::string method : {"generalized_alpha", "dopri5", "radau5", "radau9"}) {
    const Model m = load_case(test::repo_path("cases/fig13_config2_forward_endmass.json"), {"solver.method=" + method});
    const test::Trace a = test::run_trace(m), b = test::run_trace(m);
    REQUIRE(a.tip.size() == b.tip.size());
    for (size_t i = 0; i < a.tip.size(); ++i) REQUIRE(a.tip[i] == b.tip[i]);
  }
}

TEST_CASE("the step loop does not allocate") {
  for (std::string method : {"generalized_alpha", "dopri5", "radau5", "radau9"})
    for (std::string form : {"paper", "consistent"}) {
      const Model m = load_case(test::repo_path("cases/fig13_config2_forward_endmass.json"),
                                {"solver.method=" + method, "formulation=" + form});
      State s = initial_state(m);
      auto integ = make_integrator(m);
      REQUIRE(integ->begin_segment(s, 1.0).ok);
      Eigen::VectorXd q = s.q, qd = s.qd;
      bool healthy = true;  // no test macros inside the counted region
      const long before = test::allocation_count();
      for (int k = 0; k < 200 && s.t < 1.0 && healthy; ++k) {
        healthy = integ->step(s).ok && check_state(m, s).empty();
        integ->interpolate(s.t, q, qd);
      }
      const long allocs = test::allocation_count() - before;
      CHECK(healthy);
      INFO(method << " " << form);
      CHECK(allocs == 0);
      CHECK(s.t > 0.0);
    }
}

TEST_CASE("numerical failure is detected, reported with its time, and stops the run") {
  // A beam pulled far beyond its buckling load by axial deceleration blows up.
  nlohmann::json j = test::held_case(3.0);
  j["gravity"] = {-2000.0, 0.0};  // 200 g along the beam, toward the hub: compressive
  const Model bad = test::model_of(j, {"formulation=consistent", "beam.elements=8", "duration=5",
                                       "initial.tip_deflection=0.01", "beam.end_mass=50", "solver.method=dopri5"});
  const test::Trace tr = test::run_trace(bad);
  CHECK_FALSE(tr.result.ok);
  INFO("failure: " << tr.result.failure);
  CHECK(tr.result.failure.find("at t = ") != std::string::npos);
  CHECK(tr.result.t_end < 5.0);
  for (double w : tr.tip) CHECK(std::isfinite(w));
}
