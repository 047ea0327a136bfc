#pragma once
// Rigid motion of the arm at one instant, in closed form from the profiles.

#include <Eigen/Core>

#include "core/model.hpp"

namespace slidelink {

struct Kinematics {
  double t = 0.0;                 // [s]
  JointValue theta1, theta2;      // [rad, rad/s, rad/s^2]
  JointValue L;                   // free length and its rates [m, m/s, m/s^2]
  double theta = 0.0, theta_dot = 0.0, theta_ddot = 0.0;  // hub-frame angle [rad ...]
  double S = 0.0;                 // tail position x1 = L_h + L - L_t [m]; S' = L', S'' = L''
  Eigen::Vector2d o, o_dot, o_ddot;  // hub-frame origin, global [m, m/s, m/s^2]
  Eigen::Vector2d e1, e2;         // hub-frame unit vectors, global
  double a_par = 0.0, a_perp = 0.0;  // o_ddot . e1, o_ddot . e2 [m/s^2]
  double v_perp = 0.0;            // o_dot . e2 [m/s]
  double g_par = 0.0, g_perp = 0.0;  // gravity . e1, . e2 [m/s^2]
};

// From the profiles: the kinematically driven joints.
Kinematics arm_kinematics(const Model& m, double t);
// From given joint values (theta1, theta2, L with their rates).
Kinematics arm_kinematics(const Model& m, double t, const JointValue& theta1, const JointValue& theta2,
                          const JointValue& L);
// Prescribed joints from their profiles, free ones at p, pd, pdd (each
// theta1, theta2, L; the prescribed entries of p, pd, pdd are not read).
Kinematics arm_kinematics(const Model& m, double t, const Eigen::Vector3d& p, const Eigen::Vector3d& pd,
                          const Eigen::Vector3d& pdd);

// The prescribed joints' entries of p, pd (and pdd) from their profiles at t;
// free joints' entries untouched.
void prescribed_joints(const Model& m, double t, Eigen::Vector3d& p, Eigen::Vector3d& pd,
                       Eigen::Vector3d* pdd = nullptr);

// The axial force law (docs/model.md section 4, K_g): the tension at hub-frame
// position x1 from the axial inertia of everything outboard of it. The one
// home of the law: the elements' geometric stiffness, the free segment's and
// the buckling watch all read it.
struct AxialForce {
  double w2 = 0.0;      // theta_dot^2 [1/s^2]
  double A = 0.0;       // S_ddot + a_par - g_par: axial acceleration less gravity [m/s^2]
  double rho = 0.0;     // [kg/m]
  double tip_x1 = 0.0;  // S_e = S + L_t, the tip's position [m]
  double tip = 0.0;     // the end mass's part, m_e (theta_dot^2 S_e - A) [N]
  // Carried by the beam beyond x1, its own distributed inertia [N].
  double beam(double x1) const {
    return rho * (0.5 * w2 * (tip_x1 * tip_x1 - x1 * x1) - A * (tip_x1 - x1));
  }
  // The same law over one element [S_i, S_i + l]: what it adds to the force
  // carried inward (the assembly sums these from the tip) [N].
  double element(double S_i, double l) const { return rho * l * (w2 * (S_i + 0.5 * l) - A); }
  // Inside a segment from the exit at x1 = origin: the force at origin + a,
  // given T_b at origin + b (b >= a) [N].
  double inward(double T_b, double origin, double a, double b) const {
    return T_b + rho * ((w2 * origin - A) * (b - a) + 0.5 * w2 * (b * b - a * a));
  }
};
// Gravity enters A in the consistent formulation only (paper's assumption 3).
AxialForce axial_force(const Model& m, const Kinematics& k);

}  // namespace slidelink
