// Exact LTI time reference (core/modal.hpp): modal superposition of the
// fixed-length, arm-at-rest equations against a tight dopri5 run, refusal of
// time-varying cases, and conservation of the exact solution's energy.
#include <doctest/doctest.h>

#include <cmath>

#include "core/assemble.hpp"
#include "core/convergence.hpp"
#include "core/modal.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace {

std::string fv_path() { return test::repo_path("cases/stress/free_vibration_1000s.json"); }

// Max |exact - dopri5 (rtol 1e-12, atol 1e-15)| / peak over the samples of
// tip_trace(), for the free-vibration case (or its variant j) with `sets` applied.
double vs_dopri(const std::vector<std::string>& sets, const nlohmann::json& j = test::read_case(fv_path())) {
  const Model m = test::model_of(j, sets);
  std::string why;
  const auto ex = exact_lti_tip_trace(m, m.output_interval, &why);
  INFO("refused: " << why);
  REQUIRE(ex.has_value());
  std::vector<std::string> tight = sets;
  tight.insert(tight.end(), {"solver.method=dopri5", "solver.rtol=1e-12", "solver.atol=1e-15"});
  const Model d = test::model_of(j, tight);
  const TipTrace ref = tip_trace(d, d.output_interval);
  REQUIRE(ref.result.ok);
  REQUIRE(ex->t.size() == ref.t.size());
  for (size_t k = 0; k < ref.t.size(); ++k) REQUIRE(ex->t[k] == ref.t[k]);  // the same sample times
  const ErrorMetrics e = error_metrics(ex->tip, ref.tip);
  REQUIRE(e.peak_ref > 0.0);
  return e.max_abs / e.peak_ref;
}

}  // namespace

TEST_CASE("modal reference: free vibration over 2 s agrees with dopri5 at rtol 1e-12 within 1e-11 of peak") {
  // Measured (max |exact - dopri5| / peak, 401 samples): n = 4 2.1e-12, n = 8 2.1e-12, paper + end
  // mass 2.0e-13, gravity 8.8e-13. The difference is dopri5's own error: it scales with its rtol
  // (n = 4: 1.6e-8, 1.9e-10, 2.1e-12 at rtol 1e-8, 1e-10, 1e-12).
  const std::vector<std::string> base = {"duration=2", "output.interval=0.005"};
  SUBCASE("n = 4, consistent, free-segment transition element") {
    const double d = vs_dopri(base);
    INFO("rel diff " << d);
    CHECK(d < 1e-11);  // measured 2.1e-12
  }
  SUBCASE("n = 8") {
    auto s = base;
    s.push_back("beam.elements=8");
    const double d = vs_dopri(s);
    INFO("rel diff " << d);
    CHECK(d < 1e-11);  // measured 1.4e-12
  }
  SUBCASE("paper formulation, full-length transition element, end mass") {
    auto s = base;
    s.insert(s.end(), {"formulation=paper", "beam.end_mass=2", "beam.elements=6"});
    const double d = vs_dopri(s);
    INFO("rel diff " << d);
    CHECK(d < 2e-12);  // measured 3.2e-13
  }
  SUBCASE("gravity across and along the beam (static offset, geometric stiffness)") {
    nlohmann::json j = test::read_case(fv_path());
    j["gravity"] = {3.0, -9.81};
    const double d = vs_dopri(base, j);
    INFO("rel diff " << d);
    CHECK(d < 5e-12);  // measured 8.8e-13
  }
}

TEST_CASE("modal reference: quasi-static transition node (condensed) agrees with dopri5 within 5e-11 of peak") {
  // Node 3 of 4 is 0.018 m = 0.02 l past the exit (< 0.05 l): condensed. Measured 1.0e-11 (n = 4),
  // 1.4e-12 (n = 8), again scaling with dopri5's rtol.
  const std::vector<std::string> node3 = {"duration=2", "output.interval=0.005", "joints.slide.start=0.918",
                                          "beam.elements=4", "beam.transition_element=full_length"};
  const auto sol = lti_solution(load_case(fv_path(), node3));
  REQUIRE(sol.has_value());
  CHECK(sol->mesh.quasi_static);
  CHECK(sol->condensed == 2);
  const double d = vs_dopri(node3);
  INFO("rel diff " << d);
  CHECK(d < 5e-11);  // measured 1.1e-11
  // And with more nodes outside the hub.
  const double d8 = vs_dopri({"duration=2", "output.interval=0.005", "joints.slide.start=1.818", "beam.elements=8"});
  INFO("rel diff n = 8 " << d8);
  CHECK(d8 < 1e-11);  // measured 1.3e-12
}

TEST_CASE("modal reference: refuses deploying, rotating and spinning cases with a reason") {
  std::string why;
  CHECK_FALSE(exact_lti_tip_trace(load_case(test::repo_path("cases/fig04_deploy.json")), 0.01, &why));
  CHECK(why.find("free length") != std::string::npos);
  why.clear();
  CHECK_FALSE(exact_lti_tip_trace(load_case(test::repo_path("cases/stress/spin_up_full_turn.json")), 0.01, &why));
  CHECK(why.find("arm moves") != std::string::npos);
  why.clear();
  CHECK_FALSE(exact_lti_tip_trace(load_case(test::repo_path("cases/stress/steady_spin_resonance.json")), 0.01, &why));
  CHECK(why.find("arm moves") != std::string::npos);
  why.clear();
  CHECK_FALSE(exact_lti_tip_trace(load_case(test::repo_path("cases/fig07_deploy_rotate.json")), 0.01, &why));
  CHECK_FALSE(why.empty());
  // Held joints but a shoulder that moves the hub.
  CHECK_FALSE(lti_solution(load_case(fv_path(), {"joints.theta1.profile=constant_rate", "joints.theta1.rate=0.5"})));
}

TEST_CASE("modal reference: energy of the exact solution is constant over 1000 s to 5e-14") {
  const Model m = load_case(fv_path());
  const auto sol = lti_solution(m);
  REQUIRE(sol.has_value());
  Eigen::VectorXd q, qd;
  sol->state(0.0, q, qd);
  const State s0 = initial_state(m);
  CHECK((q - s0.q).cwiseAbs().maxCoeff() < 1e-15);  // starts from the run's initial state
  CHECK(qd.cwiseAbs().maxCoeff() < 1e-13);
  const double E0 = elastic_energy(m, sol->mesh, q, qd);
  REQUIRE(E0 > 0.0);
  double worst = 0.0;
  for (int k = 0; k <= 10000; ++k) {
    const double t = 0.1 * k;
    sol->state(t, q, qd);
    CHECK(q[m.dofs - 2] == doctest::Approx(sol->tip(t)).epsilon(1e-14));
    worst = std::max(worst, std::abs(elastic_energy(m, sol->mesh, q, qd) - E0) / E0);
  }
  INFO("max relative energy change " << worst);
  CHECK(worst < 5e-14);  // measured 5.5e-15
}
