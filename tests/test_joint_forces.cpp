// Inverse dynamics (core/joint_forces.hpp) against answers that share none
// of its code:
//  - the rigid limit: with the elastic coordinates frozen, the three joint
//    forces equal those of a rigid 2R+P arm (shoulder, hub, a rigid rod, the
//    end mass) by Newton-Euler on each body, with the Jacobians and the
//    accelerations taken by finite differences of the bodies' positions;
//  - the power balance of the whole model: along a prescribed run the
//    system's energy changes by the joints' work (consistent formulation),
//    to an error that shrinks with the sample spacing.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/assemble.hpp"
#include "core/joint_forces.hpp"
#include "tests/rigid_arm.hpp"
#include "tests/support.hpp"

using namespace slidelink;
using nlohmann::json;

namespace {

using test::Cycloid;
using test::RigidArm;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;


json arm_case() {
  return json::parse(R"({
    "name": "jf", "beam": {"length": 3.6, "mass_per_length": 4.015, "EI": 756.65, "elements": 8, "end_mass": 2.5},
    "hub": {"length": 0.2, "mass": 5.0, "inertia": 0.5},
    "arm": {"shoulder_length": 1.2, "shoulder_mass": 3.0, "shoulder_inertia": 1.7},
    "joints": {"theta1": {"profile": "cycloidal", "start": 0.3, "delta": 1.1, "time": 2.0},
               "theta2": {"profile": "cycloidal", "start": -0.4, "delta": 0.9, "time": 2.0},
               "slide": {"profile": "cycloidal", "start": 1.7, "delta": 0.8, "time": 2.0}},
    "gravity": [0.4, -9.81], "formulation": "consistent", "duration": 2.0})");
}

}  // namespace

TEST_CASE("rigid limit: with the elastic coordinates frozen the joint forces are a rigid 2R+P arm's (Newton-Euler, 1e-9)") {
  for (const std::string formulation : {"consistent", "paper"}) {
    const json j = arm_case();
    const Model m = test::model_of(j, {"formulation=" + formulation});
    const RigidArm arm{1.2, 0.2, 3.6, 4.015, 2.5, 5.0, 0.5, 3.0, 1.7, V2(0.4, -9.81)};
    const Cycloid c1{0.3, 1.1, 2.0}, c2{-0.4, 0.9, 2.0}, cL{1.7, 0.8, 2.0};
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.dofs);
    for (double t : {0.13, 0.61, 1.0, 1.37, 1.88}) {
      const Kinematics k = arm_kinematics(m, t);
      const MeshStatus s = mesh_status(m, k.L.q, k.L.qd);
      const JointForces f = joint_forces(m, k, s, {zero, zero, zero});
      const V3 a1 = c1.at(t), a2 = c2.at(t), aL = cL.at(t);
      const V3 Q = arm.forces({a1[0], a2[0], aL[0]}, {a1[1], a2[1], aL[1]}, {a1[2], a2[2], aL[2]});
      const double scale = Q.cwiseAbs().maxCoeff();
      INFO(formulation << " t = " << t << ": product " << f.torque1 << " " << f.torque2 << " " << f.slide_force
                       << ", Newton-Euler " << Q.transpose());
      // Measured: below 4.6e-11 of the largest force (the differences' round-off).
      CHECK(std::abs(f.torque1 - Q[0]) < 1e-9 * scale);
      CHECK(std::abs(f.torque2 - Q[1]) < 1e-9 * scale);
      CHECK(std::abs(f.slide_force - Q[2]) < 1e-9 * scale);
    }
  }
}

namespace {

// E(t) - E(0) and the joint work W(t), sampled every `interval`.
struct Balance {
  std::vector<double> dE, W;
};
Balance balance(const Model& m, double interval) {
  Balance b;
  double E0 = NAN;
  const RunResult r = simulate(m, interval, [&](const Sample& s) {
    if (std::isnan(E0)) E0 = s.energy;
    b.dE.push_back(s.energy - E0);
    b.W.push_back(s.joint_work);
  });
  REQUIRE(r.ok);
  return b;
}

}  // namespace

TEST_CASE("power balance: along a prescribed run the energy changes by the joints' work, shrinking with the sample spacing (both formulations)") {
  // All three joints move, gravity, end mass, the free segment in the
  // transition element (consistent); no node crosses the exit (a released
  // node starts at rest, which is not the continuous model's energy). The
  // paper's rows are its own Lagrangian's (convective velocity S' u'), so
  // its energy balances too: the assembled elastic rows (core/assemble.cpp)
  // and the rigid rows (core/joint_forces.cpp) share no code but the element
  // matrices, and a term missing from either leaves a mismatch here.
  for (const std::string formulation : {"consistent", "paper"}) {
    CAPTURE(formulation);
    json j = arm_case();
    j["beam"]["elements"] = 4;
    j["joints"]["slide"]["delta"] = 0.08;
    j["initial"] = {{"tip_deflection", -0.01}};
    j["formulation"] = formulation;
    j["solver"] = {{"method", "radau9"}, {"rtol", 1e-11}, {"atol", 1e-13}};
    const Model m = test::model_of(j);
    REQUIRE(m.mesh_events.empty());
    const Balance coarse = balance(m, 2e-3), fine = balance(m, 1e-3);
    REQUIRE(fine.W.size() == 2 * coarse.W.size() - 1);
    // The trapezoidal work errs by O(dt^2): its Richardson extrapolation
    // (4 W_fine - W_coarse) / 3 leaves the model's own balance.
    double work = 0.0, err_coarse = 0.0, err_fine = 0.0, err_richardson = 0.0;
    for (size_t i = 0; i < coarse.W.size(); ++i) {
      const double Wc = coarse.W[i], Wf = fine.W[2 * i], dE = fine.dE[2 * i];
      work = std::max(work, std::abs(Wf));
      err_coarse = std::max(err_coarse, std::abs(coarse.dE[i] - Wc));
      err_fine = std::max(err_fine, std::abs(dE - Wf));
      err_richardson = std::max(err_richardson, std::abs(dE - (4.0 * Wf - Wc) / 3.0));
    }
    MESSAGE(formulation << ": |E - E0 - W| over " << work << " J of work: " << err_coarse << " J (samples 2 ms), "
                        << err_fine << " J (1 ms), " << err_richardson << " J (Richardson)");
    // Measured, consistent: 3.4e-3, 8.4e-4 (ratio 4.02) and 6.7e-6 J (1.9e-8 of the work; at 1 and 0.5 ms
    // samples 4.1e-7: O(dt^4), the extrapolated quadrature, not the model). Paper: before its own
    // rows, 0.29 J (8.9e-4 of the work).
    CHECK(work > 100.0);
    CHECK(err_coarse < 1e-5 * 4 * work);
    CHECK(err_fine < 0.26 * err_coarse);
    CHECK(err_richardson < 1e-7 * work);
  }
}

TEST_CASE("reciprocity: the joint forces' elastic accelerations are the assembled elastic rows' joint accelerations (one symmetric mass matrix)") {
  // A Lagrangian system has one symmetric mass matrix: d Q_j / d q''_k (the
  // rigid rows, core/joint_forces.cpp) must equal d R_k / d p''_j, R the
  // elastic rows M q'' + D q' + K q - f as core/assemble.cpp builds them (the
  // geometric stiffness carries S'' and a_par). Both sides are affine in the
  // accelerations, so unit steps measure them exactly. Paper: its convective
  // terms (S'' C^T, the end mass's S'' w'_tip) against the rows' S' u_x u_t.
  for (const std::string formulation : {"consistent", "paper"}) {
  CAPTURE(formulation);
  json j = arm_case();
  j["beam"]["elements"] = 6;
  j["formulation"] = formulation;
  const Model m = test::model_of(j);
  const double t = 0.77;
  const Kinematics k = arm_kinematics(m, t);
  const MeshStatus s = mesh_status(m, k.L.q, k.L.qd);
  REQUIRE(s.transition >= 0);
  REQUIRE(!s.quasi_static);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.dofs), qd = q, qdd = q;
  for (int i = s.dof_offset; i < m.dofs; ++i) {  // a smooth deflection with rates
    q[i] = 1e-2 * std::sin(0.7 * i + 0.3);
    qd[i] = 3e-2 * std::cos(1.3 * i);
  }
  // Elastic rows' residual at kinematics kk (M q'' left out: it does not depend on p'').
  auto elastic = [&](const Kinematics& kk) {
    System sys(m);
    assemble_mass(m, s, sys.M);  // sizes the system to the active DOFs
    assemble_dkf(m, kk, s, sys);
    const int N = s.active_dofs, off = s.dof_offset;
    Eigen::VectorXd r(N), qa = q.segment(off, N), va = qd.segment(off, N), Kq(N), Dv(N);
    sys.K.multiply(qa.data(), Kq.data());
    sys.D.multiply(va.data(), Dv.data());
    r = Kq + Dv - sys.f.head(N);
    return r;
  };
  // The motion with joint j's acceleration one unit higher.
  auto bumped = [&](int jj) {
    Kinematics b = k;
    const V2 r_perp(-std::sin(k.theta1.q), std::cos(k.theta1.q));
    if (jj == 0) b.theta1.qdd += 1, b.theta_ddot += 1, b.o_ddot += m.arm.shoulder_length * r_perp;
    if (jj == 1) b.theta2.qdd += 1, b.theta_ddot += 1;
    if (jj == 2) b.L.qdd += 1;
    b.a_par = b.o_ddot.dot(b.e1), b.a_perp = b.o_ddot.dot(b.e2);
    return b;
  };
  const Eigen::VectorXd R0 = elastic(k);
  const JointForces Q0 = joint_forces(m, k, s, {q, qd, qdd});
  double worst = 0.0, scale = 0.0;
  for (int jj = 0; jj < 3; ++jj) {
    const Eigen::VectorXd dR = elastic(bumped(jj)) - R0;  // d R / d p''_j, N
    for (int a = 0; a < s.active_dofs; ++a) {
      Eigen::VectorXd unit = Eigen::VectorXd::Zero(m.dofs);
      unit[s.dof_offset + a] = 1.0;
      const JointForces Q1 = joint_forces(m, k, s, {q, qd, unit});
      const double dQ = jj == 0 ? Q1.torque1 - Q0.torque1 : jj == 1 ? Q1.torque2 - Q0.torque2 : Q1.slide_force - Q0.slide_force;
      worst = std::max(worst, std::abs(dQ - dR[a]));
      scale = std::max(scale, std::abs(dR[a]));
    }
  }
  MESSAGE(formulation << " mass-matrix reciprocity: worst |dQ/dq'' - dR/dp''| " << worst << " against " << scale);
  CHECK(scale > 1.0);
  // Measured: 7.0e-12 against 12.0 (5.9e-13).
  CHECK(worst < 5e-12 * scale);
  }
}
