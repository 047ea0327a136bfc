#include "core/kinematics.hpp"

#include <cmath>

namespace slidelink {

Kinematics arm_kinematics(const Model& m, double t) {
  return arm_kinematics(m, t, evaluate(m.theta1, t), evaluate(m.theta2, t), evaluate(m.slide, t));
}

Kinematics arm_kinematics(const Model& m, double t, const Eigen::Vector3d& p, const Eigen::Vector3d& pd,
                          const Eigen::Vector3d& pdd) {
  const Profile* prof[3] = {&m.theta1, &m.theta2, &m.slide};
  JointValue v[3];
  for (int j = 0; j < 3; ++j) v[j] = m.drives[j].free ? JointValue{p[j], pd[j], pdd[j]} : evaluate(*prof[j], t);
  return arm_kinematics(m, t, v[0], v[1], v[2]);
}

void prescribed_joints(const Model& m, double t, Eigen::Vector3d& p, Eigen::Vector3d& pd, Eigen::Vector3d* pdd) {
  const Profile* prof[3] = {&m.theta1, &m.theta2, &m.slide};
  for (int j = 0; j < 3; ++j) {
    if (m.drives[j].free) continue;
    const JointValue v = evaluate(*prof[j], t);
    p[j] = v.q, pd[j] = v.qd;
    if (pdd) (*pdd)[j] = v.qdd;
  }
}

Kinematics arm_kinematics(const Model& m, double t, const JointValue& theta1, const JointValue& theta2,
                          const JointValue& L) {
  Kinematics k;
  k.t = t;
  k.theta1 = theta1;
  k.theta2 = theta2;
  k.L = L;
  k.theta = k.theta1.q + k.theta2.q;
  k.theta_dot = k.theta1.qd + k.theta2.qd;
  k.theta_ddot = k.theta1.qdd + k.theta2.qdd;
  k.S = m.hub.length + k.L.q - m.beam.length;

  const double ls = m.arm.shoulder_length;
  const double c1 = std::cos(k.theta1.q), s1 = std::sin(k.theta1.q);
  const Eigen::Vector2d r(c1, s1), r_perp(-s1, c1);
  k.o = ls * r;
  k.o_dot = ls * k.theta1.qd * r_perp;
  k.o_ddot = ls * (k.theta1.qdd * r_perp - k.theta1.qd * k.theta1.qd * r);

  const double c = std::cos(k.theta), s = std::sin(k.theta);
  k.e1 = {c, s};
  k.e2 = {-s, c};
  k.a_par = k.o_ddot.dot(k.e1);
  k.a_perp = k.o_ddot.dot(k.e2);
  k.v_perp = k.o_dot.dot(k.e2);
  k.g_par = m.gravity.dot(k.e1);
  k.g_perp = m.gravity.dot(k.e2);
  return k;
}

AxialForce axial_force(const Model& m, const Kinematics& k) {
  AxialForce a;
  a.w2 = k.theta_dot * k.theta_dot;
  a.A = k.L.qdd + k.a_par - (m.formulation == Formulation::paper ? 0.0 : k.g_par);
  a.rho = m.beam.mass_per_length;
  a.tip_x1 = k.S + m.beam.length;
  a.tip = m.beam.end_mass * (a.w2 * a.tip_x1 - a.A);
  return a;
}

}  // namespace slidelink
