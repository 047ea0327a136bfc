// Time histories: mesh convergence, the two integrators against each other on
// every paper case, determinism, and a step loop that never allocates.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "core/integrator.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace slidelink::test {
long allocation_count();
}

TEST_CASE("deploying and rotating beam: n = 4, 8, 16, 32 approach n = 64 monotonically (n=32 within 0.1% of peak)") {
  // Measured max error / peak at n = 4, 8, 16, 32: paper 3.9e-2, 1.0e-2,
  // 2.2e-3, 4.8e-4; consistent 3.4e-2, 8.3e-3, 1.6e-3, 3.5e-4.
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
  // Max |tip difference| / peak, generalized-alpha at dt = 1e-4 against
  // dopri5 at rtol 1e-8, with the default quasi-static transition rule
  // (eps < 0.05 l, 0.005 l while deploying). Measured (doctest -s): fig04
  // 3.1e-4, fig05 5.9e-3, fig06 1.8e-5, fig07 3.6e-4, fig08 2.2e-3, fig10
  // 2.5e-5, fig10 end mass 1.9e-6, fig11 6.9e-7, fig11 end mass 4.5e-7, fig13
  // 4.3e-5, fig13 end mass 3.7e-6, fig14 2.5e-6, fig14 end mass 1.0e-6. The
  // largest are the generalized-alpha time error right after a release and,
  // for constant-speed retraction (fig05, fig08), a node entering the hub at
  // full speed: fig05 keeps its bound below the 2% it had without the rule.
  const std::map<std::string, double> tol = {
      {"fig04_deploy", 1e-3},           {"fig05_retract", 1e-2},
      {"fig06_deploy_endmass", 1e-4},   {"fig07_deploy_rotate", 1.5e-3},
      {"fig08_retract_rotate", 7e-3},   {"fig10_config1_forward", 1e-4},
      {"fig10_config1_forward_endmass", 1e-5}, {"fig11_config1_reverse", 5e-6},
      {"fig11_config1_reverse_endmass", 3e-6}, {"fig13_config2_forward", 2e-4},
      {"fig13_config2_forward_endmass", 2e-5}, {"fig14_config2_reverse", 1e-5},
      {"fig14_config2_reverse_endmass", 5e-6}};
  namespace fs = std::filesystem;
  int cases = 0;
  for (const auto& e : fs::directory_iterator(test::repo_path("cases"))) {
    if (e.path().extension() != ".json") continue;
    const std::string name = e.path().stem().string();
    INFO(name);
    REQUIRE(tol.count(name) == 1);  // a new case needs its measured bound here
    const Model ga = load_case(e.path().string(), {"solver.method=generalized_alpha", "solver.dt=1e-4"});
    const Model dp = load_case(e.path().string(), {"solver.method=dopri5", "solver.rtol=1e-8", "solver.atol=1e-11"});
    const test::Trace a = test::run_trace(ga), b = test::run_trace(dp);
    REQUIRE(a.result.ok);
    REQUIRE(b.result.ok);
    REQUIRE(a.tip.size() == b.tip.size());
    const double rel = test::max_diff(a.tip, b.tip) / b.peak();
    INFO(name << ": max difference / peak = " << rel);
    CHECK(rel < tol.at(name));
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

TEST_CASE("the allocation counter sees Eigen's heap (std::malloc) and operator new") {
  // The counter's own check: a no-allocation test with a counter that misses
  // Eigen's allocations would pass whatever the step loop does.
  const long before = test::allocation_count();
  Eigen::VectorXd v(64);
  v.setOnes();
  const long eigen_allocs = test::allocation_count() - before;
  auto p = std::make_unique<double[]>(64);
  const long new_allocs = test::allocation_count() - before - eigen_allocs;
  CHECK(v.sum() + p[0] == 64.0);
  CHECK(eigen_allocs == 1);
  CHECK(new_allocs == 1);
}

TEST_CASE("the step loop does not allocate") {
  // Every core integrator, both formulations, a case with segments of every
  // kind (quasi-static, free segment, end of motion); 200 steps and their
  // dense output, counted through malloc (tests/alloc_counter.cpp).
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
  // The coupled solve too (free joints): the PD-tracked and the played-back tables.
  for (std::string c : {"config2_pd_endmass", "config2_played_back_endmass", "torque_step_theta2", "free_floating"})
  for (std::string method : {"generalized_alpha", "dopri5", "radau9", "radau5"}) {
    const Model m = load_case(test::repo_path("cases/coupled/" + c + ".json"), {"solver.method=" + method});
    State s = initial_state(m);
    auto integ = make_integrator(m);
    const double t_end = m.segment_ends.empty() ? m.duration : m.segment_ends[0];
    REQUIRE(integ->begin_segment(s, t_end).ok);
    Eigen::VectorXd q = s.q, qd = s.qd;
    bool healthy = true;
    const long before = test::allocation_count();
    for (int k = 0; k < 200 && s.t < t_end && healthy; ++k) {
      healthy = integ->step(s).ok && check_state(m, s).empty();
      integ->interpolate(s.t, q, qd);
    }
    const long allocs = test::allocation_count() - before;
    INFO(c << " " << method);
    CHECK(healthy);
    CHECK(allocs == 0);
  }
}

namespace {
// The time T in a failure message "... at t = T s" (-1 without one).
double failure_time(const std::string& failure) {
  const size_t at = failure.rfind("at t = ");
  return at == std::string::npos ? -1.0 : std::stod(failure.substr(at + 7));
}
}  // namespace

TEST_CASE("generalized-alpha with a step far below the limit's reach: the step limit at t = 0, before any cast") {
  // dt = 1e-308 asked for 1e308 steps per segment; the count was cast to long
  // (undefined beyond its range, found by clang's float-cast-overflow).
  const Model m = load_case(test::repo_path("cases/fig04_deploy.json"),
                            {"solver.method=generalized_alpha", "solver.dt=1e-308"});
  const test::Trace tr = test::run_trace(m);
  INFO(tr.result.failure);
  CHECK_FALSE(tr.result.ok);
  CHECK(tr.result.failure.find("step limit reached: solver.dt = 1e-308 s needs 3e+305 steps") != std::string::npos);
  CHECK(tr.result.t_end == 0.0);
}

TEST_CASE("numerical failure: a step-size collapse and the step limit are reported as numerical, with cause and time, and stop the run") {
  // fig04 without the quasi-static rule: right after the first release the
  // transition stiffness EI/eps^3 puts an eigenvalue near 1e6 rad/s on the
  // mesh, and dopri5's stable step falls below h_min = 1e-5 s. The axial load
  // of a deploying beam stays far below buckling: numerics, not physics.
  const std::string path = test::repo_path("cases/fig04_deploy.json");
  struct Failing {
    std::vector<std::string> sets;
    std::string cause;
  };
  const Failing runs[] = {
      {{"solver.method=dopri5", "solver.quasi_static_length=0", "solver.h_min=1e-5"}, "step-size collapse (h = "},
      {{"solver.method=radau9", "solver.max_steps=50"}, "step limit reached"},
      {{"solver.method=dopri5", "solver.max_steps=50"}, "step limit reached"},
      // generalized-alpha ignored the limit, and a failing spectral run went
      // undiagnosed, before issue 18.
      {{"solver.method=generalized_alpha", "solver.max_steps=50"}, "step limit reached"},
      {{"beam.discretisation=spectral", "formulation=consistent", "solver.max_steps=50"}, "step limit solver.max_steps reached"},
  };
  for (const Failing& f : runs) {
    const Model m = load_case(path, f.sets);
    REQUIRE(!m.mesh_events.empty());
    const test::Trace tr = test::run_trace(m);
    INFO(f.sets[0] << " " << f.sets[1] << ": " << tr.result.failure);
    CHECK_FALSE(tr.result.ok);
    CHECK_FALSE(tr.result.physical);
    CHECK(tr.result.failure.find("numerical failure (axial load stayed below buckling: ratio ") == 0);
    CHECK(tr.result.failure.find("): " + f.cause) != std::string::npos);
    CHECK(tr.result.buckling_ratio < 1.0);
    CHECK(failure_time(tr.result.failure) == doctest::Approx(tr.result.t_end).epsilon(1e-8));
    CHECK(tr.result.t_end < m.duration);
    // The collapse comes with the first release: the first step of the
    // segment it starts (measured t = 0.003 s, the event itself); 50 steps
    // reach 0.011 s (dopri5) and 0.064 s (radau9).
    if (f.cause.find("collapse") != std::string::npos) {
      CHECK(tr.result.t_end >= m.mesh_events.front());
      CHECK(tr.result.t_end < m.mesh_events.front() + 1e-3);
    } else {
      CHECK(tr.result.t_end > 1e-3);
      CHECK(tr.result.t_end < 0.2);
    }
    REQUIRE(!tr.t.empty());
    CHECK(tr.t.back() <= tr.result.t_end);  // no samples past the failure
    for (double w : tr.tip) CHECK(std::isfinite(w));
  }
}

TEST_CASE("physical instability: compression far beyond buckling is reported as physical, with the load and time, and stops the run") {
  // 200 g along the beam toward the hub on a 50 kg end mass: the axial load
  // is many times the buckling load and the linear beam blows up.
  nlohmann::json j = test::held_case(3.0);
  j["gravity"] = {-2000.0, 0.0};
  const Model m = test::model_of(j, {"formulation=consistent", "beam.elements=8", "duration=5",
                                     "initial.tip_deflection=0.01", "beam.end_mass=50", "solver.method=dopri5"});
  const test::Trace tr = test::run_trace(m);
  INFO("failure: " << tr.result.failure);
  CHECK_FALSE(tr.result.ok);
  CHECK(tr.result.physical);
  CHECK(tr.result.failure.find("physical instability: axial compression ") == 0);
  CHECK(tr.result.failure.find("exceeded the buckling load") != std::string::npos);
  CHECK(tr.result.buckling_ratio > 1.0);
  CHECK(failure_time(tr.result.failure) == doctest::Approx(tr.result.t_end).epsilon(1e-8));
  CHECK(tr.result.t_end < 5.0);
  for (double w : tr.tip) CHECK(std::isfinite(w));
}
