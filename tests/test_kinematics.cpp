// Profiles, arm kinematics and mesh events: closed forms against numerical
// differentiation and against the analytic crossing times.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/kinematics.hpp"
#include "core/mesh.hpp"
#include "tests/support.hpp"

using namespace slidelink;

TEST_CASE("profiles: rates are the derivatives of the values (central differences, tol 1e-6)") {
  const Profile ps[] = {{ProfileKind::hold, 0.3, 0, 0, 1, 0},
                        {ProfileKind::constant_rate, 1.8, 0.3, 0, 1, 0},
                        {ProfileKind::cycloidal, 1.8, 1.0, 1.0, 4.0, 0.5}};
  for (const Profile& p : ps)
    for (double t : {0.7, 1.3, 2.2, 3.9}) {
      const double h = 1e-5;
      const JointValue a = evaluate(p, t - h), b = evaluate(p, t + h), c = evaluate(p, t);
      CHECK((b.q - a.q) / (2 * h) == doctest::Approx(c.qd).epsilon(1e-6));
      CHECK((b.qd - a.qd) / (2 * h) == doctest::Approx(c.qdd).epsilon(1e-6));
    }
  const Profile cyc{ProfileKind::cycloidal, 1.8, 1.0, 1.0, 4.0, 0.5};
  CHECK(evaluate(cyc, 0.0).q == 1.8);
  CHECK(evaluate(cyc, 10.0).q == doctest::Approx(2.8));
  CHECK(evaluate(cyc, 4.5).qd == doctest::Approx(0.0));
  CHECK(evaluate(cyc, 2.5).qd == doctest::Approx(2.0 * 1.0 / 4.0));  // peak rate 2 d / T
}

TEST_CASE("profile breaks: a cycloidal motion's start and end inside the run, merged with the node crossings into the segment ends") {
  auto breaks = [](const Profile& p, double T) {
    std::vector<double> b;
    profile_breaks(p, T, b);
    return b;
  };
  const Profile cyc{ProfileKind::cycloidal, 1.8, 0.0, 1.0, 4.0, 0.5};
  CHECK(breaks(cyc, 6.0) == std::vector<double>{0.5, 4.5});
  CHECK(breaks(cyc, 3.0) == std::vector<double>{0.5});       // ends after the run
  CHECK(breaks(cyc, 4.5) == std::vector<double>{0.5});       // ends with it
  CHECK(breaks({ProfileKind::cycloidal, 1.8, 0.0, 1.0, 4.0, 0.0}, 6.0) == std::vector<double>{4.0});  // starts with it
  CHECK(breaks({ProfileKind::cycloidal, 1.8, 0.0, 0.0, 4.0, 0.5}, 6.0).empty());  // no motion
  CHECK(breaks({ProfileKind::constant_rate, 1.8, 0.3, 0.0, 1.0, 0.0}, 6.0).empty());
  CHECK(breaks({ProfileKind::hold, 1.8, 0.0, 0.0, 1.0, 0.0}, 6.0).empty());

  // fig13: all three joints end their motion at 4 s; the slide crosses nodes before that.
  const Model m = load_case(test::repo_path("cases/fig13_config2_forward.json"), {"beam.elements=8"});
  REQUIRE(m.profile_breaks == std::vector<double>{4.0});
  REQUIRE(!m.mesh_events.empty());
  CHECK(m.segment_ends.size() == m.mesh_events.size() + 1);
  CHECK(std::is_sorted(m.segment_ends.begin(), m.segment_ends.end()));
  CHECK(std::adjacent_find(m.segment_ends.begin(), m.segment_ends.end()) == m.segment_ends.end());
  CHECK(std::count(m.segment_ends.begin(), m.segment_ends.end(), 4.0) == 1);
  for (double t : m.mesh_events) CHECK(std::count(m.segment_ends.begin(), m.segment_ends.end(), t) == 1);
}

TEST_CASE("arm kinematics: hub-frame origin rates match finite differences (tol 5e-10)") {
  const Model m = test::model_of(test::paper_case(), {"joints.theta1.profile=cycloidal", "joints.theta1.delta=1.5707963",
                                                     "joints.theta1.time=4", "joints.theta2.profile=constant_rate",
                                                     "joints.theta2.start=0", "joints.theta2.rate=0.1",
                                                     "joints.theta1.start=0"});
  for (double t : {0.3, 1.7, 3.1}) {
    const double h = 1e-5;
    const Kinematics a = arm_kinematics(m, t - h), b = arm_kinematics(m, t + h), k = arm_kinematics(m, t);
    // Measured up to 2.2e-11 and 5.1e-11 (truncation and round-off of h = 1e-5).
    CHECK(((b.o - a.o) / (2 * h) - k.o_dot).norm() < 3e-10);
    CHECK(((b.o_dot - a.o_dot) / (2 * h) - k.o_ddot).norm() < 5e-10);
    CHECK((b.theta - a.theta) / (2 * h) == doctest::Approx(k.theta_dot).epsilon(1e-6));
    CHECK(k.e1.dot(k.e2) == doctest::Approx(0.0));
    CHECK(k.o.norm() == doctest::Approx(1.0));  // shoulder length
    CHECK(k.S == doctest::Approx(m.hub.length + k.L.q - m.beam.length));
  }
}

TEST_CASE("mesh events: crossing times of a constant-rate slide are exact (tol 1e-12 s), each quasi-static level in its own direction") {
  // Node j (0-based) is released when L - L_t + j l = release: t = (L_t - j l + r - L0) / V,
  // and passes a quasi-static level at the same formula with that level:
  // quasi_static_length when retracting, quasi_static_deploy_length when deploying.
  for (const std::string deploy : {"-1", "0", "0.02"})
    for (double V : {0.3, -0.3}) {
      nlohmann::json j = test::paper_case();
      j["joints"]["slide"]["rate"] = V;
      j["solver"]["quasi_static_deploy_length"] = std::stod(deploy);
      const Model m = test::model_of(j);
      REQUIRE(m.solver.quasi_static_length > m.solver.release_length);
      CHECK(m.solver.quasi_static_deploy_length == doctest::Approx(deploy == "-1" ? 0.1 * m.solver.quasi_static_length : std::stod(deploy)));
      std::vector<double> levels = {m.solver.release_length};
      const double qs = V < 0 ? m.solver.quasi_static_length : m.solver.quasi_static_deploy_length;
      if (qs > m.solver.release_length) levels.push_back(qs);
      std::vector<double> expect;
      for (double level : levels)
        for (int k = 0; k <= m.beam.elements; ++k) {
          const double t = (m.beam.length - k * m.element_length + level - 1.8) / V;
          if (t > 0 && t < m.duration) expect.push_back(t);
        }
      std::sort(expect.begin(), expect.end());
      INFO("deploy length " << deploy << ", V = " << V);
      REQUIRE(m.mesh_events.size() == expect.size());
      for (size_t i = 0; i < expect.size(); ++i) CHECK(std::abs(m.mesh_events[i] - expect[i]) < 1e-12);
    }
}

TEST_CASE("mesh status: the quasi-static length is quasi_static_length unless the free length grows, then quasi_static_deploy_length (default 0.1 of it)") {
  const Model m = test::model_of(test::paper_case());
  REQUIRE(m.solver.quasi_static_deploy_length == doctest::Approx(0.1 * m.solver.quasi_static_length));
  for (double f : {0.05, 0.5})  // node 2 below both lengths, then between them
    for (double rate : {-0.3, 0.0, 0.3}) {
      const double eps = f * m.solver.quasi_static_length;
      const MeshStatus s = mesh_status(m, 1.8 + eps, rate);
      INFO("eps = " << eps << " m, L' = " << rate);
      REQUIRE(s.transition_free == doctest::Approx(eps));
      CHECK(s.quasi_static == (eps < (rate > 0 ? m.solver.quasi_static_deploy_length : m.solver.quasi_static_length)));
    }
}

TEST_CASE("mesh status: frozen suffix, transition element and its free length") {
  const Model m = test::model_of(test::paper_case());
  const MeshStatus s = mesh_status(m, 2.0);  // nodes at -1.6, -0.7, 0.2, 1.1, 2.0 past the exit
  CHECK(s.first_active == 2);
  CHECK(s.transition == 1);
  CHECK(s.transition_free == doctest::Approx(0.2));
  CHECK(s.active_dofs == 6);
  const MeshStatus r = mesh_status(m, 1.8 + 0.5 * m.solver.release_length);  // node 2 just past, not released
  CHECK(r.first_active == 3);
}
