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

Kinematics arm_kinematics(const Model& m, double t);

}  // namespace slidelink
