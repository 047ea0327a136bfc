#pragma once
// Inverse dynamics (docs/model.md section 7; derivation in docs/coupled-dynamics.md):
// the generalised forces the three joints exert on the whole system for a
// given motion, and the system's energy. The rigid rows of the model's
// Lagrangian truncated at second order in the elastic coordinates, the one
// whose elastic rows the assembly (core/assemble.hpp) integrates.

#include <Eigen/Core>

#include "core/kinematics.hpp"
#include "core/mesh.hpp"

namespace slidelink {

struct JointForces {
  double torque1 = 0.0;      // conjugate to theta1 [N m]
  double torque2 = 0.0;      // conjugate to theta2 (relative angle) [N m]
  double slide_force = 0.0;  // conjugate to the free length L [N]
  // Power the joints deliver at the motion k [W].
  double power(const Kinematics& k) const {
    return torque1 * k.theta1.qd + torque2 * k.theta2.qd + slide_force * k.L.qd;
  }
};

// The elastic motion at one instant, full size 2(n+1), frozen entries zero.
struct ElasticMotion {
  const Eigen::VectorXd& q;    // [m, rad]
  const Eigen::VectorXd& qd;   // [m/s, rad/s]
  const Eigen::VectorXd& qdd;  // [m/s^2, rad/s^2]
};

// The forces the joints need for the rigid motion k with the beam moving as e
// (mesh status s, its free length at k). Consistent formulation: the exact
// rigid rows of the truncated Lagrangian. Paper formulation: the rows of its
// own Lagrangian: the convective velocity S' u', gravity kept off the elastic
// coordinates (its assumption 3), the end mass pulled back by 1/2 L w'_tip^2.
JointForces joint_forces(const Model& m, const Kinematics& k, const MeshStatus& s, const ElasticMotion& e);

// Both at once (one pass over the beam): what a run's samples report. The
// energy: kinetic plus potential of the whole system (shoulder, hub, beam
// inside and outside the hub, end mass; bending and gravity), to the same
// second order as the equations.
struct InverseDynamics {
  JointForces joints;
  double energy = 0.0;  // [J]
};
InverseDynamics inverse_dynamics(const Model& m, const Kinematics& k, const MeshStatus& s, const ElasticMotion& e);

}  // namespace slidelink
