// CVODE baselines (sundials/): the banded Newton solve, agreement with dopri5
// and energy conservation.
#include <doctest/doctest.h>

#include <Eigen/LU>
#include <cmath>
#include <map>

#include "core/convergence.hpp"
#include "core/assemble.hpp"
#include "core/kinematics.hpp"
#include "core/modal.hpp"
#include "sundials/cvode_integrator.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace {
struct Registered {
  Registered() { register_sundials_integrators(); }
} registered;
}  // namespace

TEST_CASE("cvode Newton solve: the banded reduction equals a dense LU of I - gamma J (every segment, both formulations)") {
  // Deploying, rotating beam with an end mass: D, the motion-induced K, a
  // time-varying M (transition element) and condensed quasi-static segments.
  const std::string path = test::repo_path("cases/fig07_deploy_rotate.json");
  int with_D = 0, condensed = 0, checked = 0;
  for (std::string form : {"paper", "consistent"}) {
    const Model m = load_case(path, {"formulation=" + form, "beam.elements=6", "beam.end_mass=2",
                                     "solver.quasi_static_deploy_length=0.05"});  // long condensed segments while deploying
    std::vector<double> bounds = {0.0};
    bounds.insert(bounds.end(), m.mesh_events.begin(), m.mesh_events.end());
    bounds.push_back(m.duration);
    Dynamics dyn(m);
    BandNewtonSolver solver(m.dofs);
    for (size_t k = 0; k + 1 < bounds.size(); ++k) {
      const double t = 0.5 * (bounds[k] + bounds[k + 1]);  // inside segment k
      const Kinematics kin = arm_kinematics(m, t);
      REQUIRE(dyn.begin_segment(mesh_status(m, kin.L.q, kin.L.qd)));
      dyn.assemble_at(t);
      const System& sys = dyn.system();
      const int N = dyn.size();
      if (N == 0) continue;
      REQUIRE(sys.size() == N);
      with_D += sys.has_D;
      condensed += dyn.offset() != dyn.mesh().dof_offset;
      const Eigen::MatrixXd M = sys.M.dense(), K = sys.K.dense();
      const Eigen::MatrixXd D = sys.has_D ? sys.D.dense() : Eigen::MatrixXd::Zero(N, N);
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * N, 2 * N);
      J.topRightCorner(N, N).setIdentity();
      J.bottomLeftCorner(N, N) = -M.lu().solve(K);
      J.bottomRightCorner(N, N) = -M.lu().solve(D);
      for (double gamma : {1e-6, 1e-4, 1e-2, 0.1}) {  // CVODE's h l_1 [s]
        REQUIRE(solver.factor(sys.M, sys.has_D ? &sys.D : nullptr, sys.K, gamma));
        const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2 * N, 2 * N) - gamma * J;
        const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(2 * N, -1.0, 2.0).array().sin();
        const Eigen::VectorXd ref = A.partialPivLu().solve(b);
        Eigen::VectorXd x(2 * N);
        solver.solve(b.data(), x.data());
        INFO(form << " segment " << k << " t = " << t << " N = " << N << " gamma = " << gamma);
        CHECK((x - ref).norm() <= 1e-10 * ref.norm());
        CHECK((A * x - b).norm() <= 1e-12 * (A.norm() * x.norm() + b.norm()));
        ++checked;
      }
    }
  }
  CHECK(with_D > 0);     // the paper formulation's gyroscopic term was exercised
  CHECK(condensed > 0);  // and a quasi-static segment
  CHECK(checked > 16);
}

TEST_CASE("cvode_bdf and cvode_adams agree with dopri5 on fig04 (rtol 1e-9 vs 1e-10: max difference < 3e-7 / 3e-8 of peak)") {
  // Measured: cvode_bdf 5.4e-8, cvode_adams 4.1e-9.
  const std::string path = test::repo_path("cases/fig04_deploy.json");
  const TipTrace ref = tip_trace(load_case(path, {"solver.method=dopri5", "solver.rtol=1e-10", "solver.atol=1e-13"}), 0.005);
  REQUIRE(ref.result.ok);
  for (std::string method : {"cvode_bdf", "cvode_adams"}) {
    const Model m = load_case(path, {"solver.method=" + method, "solver.rtol=1e-9", "solver.atol=1e-12"});
    const TipTrace tr = tip_trace(m, 0.005);
    REQUIRE(tr.result.ok);
    REQUIRE(tr.tip.size() == ref.tip.size());
    const double rel = error_metrics(tr.tip, ref.tip).max_abs / ref.peak();
    INFO(method << ": " << tr.result.stats.steps << " steps, max difference / peak = " << rel);
    CHECK(rel < (method == "cvode_bdf" ? 3e-7 : 3e-8));
    CHECK(tr.result.stats.segments == static_cast<int>(m.segment_ends.size()) + 1);
  }
}

TEST_CASE("cvode free vibration at fixed length: energy conserved (rtol 1e-10: drift < 1e-8 over 2 s)") {
  // Max |E / E(0) - 1|. Measured: cvode_bdf paper 1.8e-9, consistent 1.9e-10;
  // cvode_adams paper 2.3e-11, consistent 9.9e-12.
  const std::map<std::string, double> tol = {{"paper cvode_bdf", 1e-8}, {"consistent cvode_bdf", 1e-9},
                                             {"paper cvode_adams", 1e-10}, {"consistent cvode_adams", 5e-11}};
  for (std::string form : {"paper", "consistent"})
    for (std::string method : {"cvode_bdf", "cvode_adams"}) {
      const Model m = test::model_of(test::held_case(2.0), {"formulation=" + form, "duration=2", "solver.method=" + method,
                                                            "solver.rtol=1e-10", "solver.atol=1e-13", "beam.end_mass=1.5"});
      const test::Trace tr = test::run_trace(m, 0.01, true);
      REQUIRE(tr.result.ok);
      double drift = 0;
      for (double e : tr.energy) drift = std::max(drift, std::abs(e / tr.energy.front() - 1));
      INFO(form << " " << method << " drift " << drift);
      CHECK(tr.energy.front() > 0.0);
      CHECK(drift < tol.at(form + " " + method));
    }
}

TEST_CASE("cvode: a case naming cvode_bdf loads once registered, and a step never passes the segment end") {
  const Model m = load_case(test::repo_path("cases/fig04_deploy.json"), {"solver.method=cvode_bdf"});
  auto integ = make_integrator(m);
  State s = initial_state(m);
  const double t_end = m.mesh_events.empty() ? 0.5 : m.mesh_events.front();
  REQUIRE(integ->begin_segment(s, t_end).ok);
  int steps = 0;
  while (s.t < t_end && steps < 100000) {
    REQUIRE(integ->step(s).ok);
    CHECK(s.t <= t_end);
    ++steps;
  }
  CHECK(s.t == t_end);
  Eigen::VectorXd q = s.q, qd = s.qd;
  integ->interpolate(s.t, q, qd);
  CHECK((q - s.q).norm() <= 1e-12 * s.q.norm());
}

TEST_CASE("cvode dense output inside a step against the exact modal solution of a held beam: its own error 1e-3 of a straight line's") {
  // Free vibration at fixed length (n = 4): lti_solution() is exact. The
  // interpolant is evaluated at the middle of every step and compared with it,
  // relative to the peak tip deflection, next to the step ends' own error.
  const std::string path = test::repo_path("cases/stress/free_vibration_1000s.json");
  for (std::string method : {"cvode_bdf", "cvode_adams"}) {
    const Model m = load_case(path, {"duration=1", "solver.method=" + method, "solver.rtol=1e-8", "solver.atol=1e-11"});
    const auto sol = lti_solution(m);
    REQUIRE(sol.has_value());
    auto integ = make_integrator(m);
    State s = initial_state(m);
    REQUIRE(integ->begin_segment(s, m.duration).ok);
    const double peak = std::abs(m.initial_tip_deflection);
    const int tip = m.dofs - 2;
    Eigen::VectorXd q = s.q, qd = s.qd, qx, qdx;
    // The error carried along from the step ends cancels in the defect
    // e(t_mid) - (e(t0) + e(t1)) / 2 (e = run - exact): what is left is the
    // interpolant's own error, next to that of a straight line between the ends.
    double e0 = 0.0, end_err = 0.0, defect = 0.0, defect_linear = 0.0, rate_err = 0.0, rate_peak = 0.0;
    double w0 = s.q[tip];
    int steps = 0;
    while (s.t < m.duration && steps < 100000) {
      const double t0 = s.t;
      REQUIRE(integ->step(s).ok);
      ++steps;
      sol->state(s.t, qx, qdx);
      const double e1 = s.q[tip] - qx[tip], w1 = s.q[tip];
      end_err = std::max(end_err, std::abs(e1) / peak);
      const double tm = 0.5 * (t0 + s.t);
      integ->interpolate(tm, q, qd);
      sol->state(tm, qx, qdx);
      defect = std::max(defect, std::abs(q[tip] - qx[tip] - 0.5 * (e0 + e1)) / peak);
      defect_linear = std::max(defect_linear, std::abs(0.5 * (w0 + w1) - qx[tip] - 0.5 * (e0 + e1)) / peak);
      rate_err = std::max(rate_err, std::abs(qd[tip] - qdx[tip]));
      rate_peak = std::max(rate_peak, std::abs(qdx[tip]));
      e0 = e1, w0 = w1;
    }
    rate_err /= rate_peak;
    INFO(method << ": " << steps << " steps; tip error / peak at the step ends " << end_err << "; mid-step defect "
                << defect << " (a straight line: " << defect_linear << "); tip rate mid-step " << rate_err
                << " of its peak");
    // Measured: cvode_bdf defect 1.1e-9 (line 4.3e-6), rate 1.9e-5; cvode_adams 3.2e-9 (2.1e-5), 2.5e-6.
    const bool bdf = method == "cvode_bdf";
    CHECK(s.t == m.duration);
    CHECK(defect < (bdf ? 5e-9 : 1.5e-8));
    CHECK(defect < 1e-3 * defect_linear);
    CHECK(rate_err < (bdf ? 1e-4 : 1e-5));
  }
}

TEST_CASE("cvode_bdf and cvode_adams joint forces agree with the spectral reference's (fig13 with end mass, n = 4: 2e-3 of peak RMS, 2e-2 max)") {
  // The spectral reference's inverse dynamics (core/spectral/forces.cpp) shares no code with the FE's;
  // CVODE's forces come from the equations at its dense state (docs/joint-forces.md).
  const std::string path = test::repo_path("cases/fig13_config2_forward_endmass.json");
  auto forces = [](const Model& m) {
    std::vector<double> f[3];
    REQUIRE(simulate(m, m.output_interval, [&](const Sample& s) {
              f[0].push_back(s.joints.torque1), f[1].push_back(s.joints.torque2), f[2].push_back(s.joints.slide_force);
            }).ok);
    return std::vector<std::vector<double>>{f[0], f[1], f[2]};
  };
  const auto ref = forces(load_case(path, {"formulation=consistent", "beam.discretisation=spectral", "solver.rtol=1e-10",
                                          "solver.atol=1e-14"}));
  for (const std::string method : {"cvode_bdf", "cvode_adams"}) {
    const auto fe = forces(load_case(path, {"formulation=consistent", "beam.elements=4", "solver.method=" + method}));
    for (int j = 0; j < 3; ++j) {
      const ErrorMetrics e = error_metrics(fe[j], ref[j]);
      MESSAGE(method << " column " << j << ": rms " << e.rms / e.peak_ref << ", max " << e.max_abs / e.peak_ref);
      CHECK(e.rms < 2e-3 * e.peak_ref);
      CHECK(e.max_abs < 2e-2 * e.peak_ref);
    }
  }
}
