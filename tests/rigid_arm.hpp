#pragma once
// A rigid 2R+P arm (shoulder, hub, a rigid rod, the end mass) by Newton-Euler
// on each body, Jacobians and accelerations by finite differences of the
// bodies' positions: the rigid limit the joint forces are checked against
// (tests/test_joint_forces.cpp, tests/test_joint_forces_runs.cpp). Shares no
// code with core/.
#include <Eigen/Dense>
#include <cmath>

namespace slidelink::test {

using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;

// A cycloidal joint motion (docs/case-format.md), written out: value, rate, acceleration at t.
struct Cycloid {
  double a, d, T;
  V3 at(double t) const {
    if (t >= T) return {a + d, 0.0, 0.0};
    const double tau = t / T, c = 2 * M_PI * tau;
    return {a + d * (tau - std::sin(c) / (2 * M_PI)), d / T * (1 - std::cos(c)), d / (T * T) * 2 * M_PI * std::sin(c)};
  }
};

// The rigid arm in joint coordinates p = (theta1, theta2, L).
struct RigidArm {
  double ls, Lh, Lt, rho, me, mh, Jh, ms, Js;
  V2 g;
  // Body positions for p.
  V2 hub(const V3& p) const { return ls * V2(std::cos(p[0]), std::sin(p[0])); }
  V2 axis(const V3& p) const { return {std::cos(p[0] + p[1]), std::sin(p[0] + p[1])}; }
  V2 rod(const V3& p) const { return hub(p) + (Lh + p[2] - 0.5 * Lt) * axis(p); }  // centre of the rod
  V2 tip(const V3& p) const { return hub(p) + (Lh + p[2]) * axis(p); }
  V2 shoulder(const V3& p) const { return 0.5 * hub(p); }

  // Newton-Euler: Q = sum_b J_b^T m_b (a_b - g) + sum_b I_b phi_b'' dphi_b/dp, J_b = dr_b/dp.
  V3 forces(const V3& p, const V3& pd, const V3& pdd) const {
    auto traj = [&](double s) -> V3 { return p + s * pd + 0.5 * s * s * pdd; };  // p'' = pdd at s = 0
    V3 Q = V3::Zero();
    auto body = [&](V2 (RigidArm::*pos)(const V3&) const, double mass, bool inertia = true) {
      // Jacobian by fourth-order central differences in each coordinate.
      Eigen::Matrix<double, 2, 3> J;
      const double h = 1e-4;
      for (int c = 0; c < 3; ++c) {
        V3 e = V3::Zero();
        e[c] = h;
        J.col(c) = (8.0 * ((this->*pos)(p + e) - (this->*pos)(p - e)) - ((this->*pos)(p + 2 * e) - (this->*pos)(p - 2 * e))) / (12 * h);
      }
      // Acceleration along the trajectory by the fourth-order second difference.
      const double k = 2e-3;
      auto r = [&](double s) { return (this->*pos)(traj(s)); };
      const V2 a = (-r(2 * k) + 16.0 * r(k) - 30.0 * r(0) + 16.0 * r(-k) - r(-2 * k)) / (12 * k * k);
      Q += J.transpose() * (mass * ((inertia ? a : V2::Zero()) - g));
    };
    body(&RigidArm::rod, rho * Lt);
    body(&RigidArm::tip, me);
    body(&RigidArm::hub, mh);
    body(&RigidArm::shoulder, ms, false);  // its weight; its inertia about the ground joint is Js below
    const double thdd = pdd[0] + pdd[1];
    Q += (rho * Lt * Lt * Lt / 12.0 + Jh) * thdd * V3(1, 1, 0);  // rod about its centre, hub about its origin
    Q += Js * pdd[0] * V3(1, 0, 0);  // the shoulder turns about the ground joint
    return Q;
  }
};

}  // namespace slidelink::test
