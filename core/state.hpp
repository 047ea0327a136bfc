#pragma once
// The small mutable state of a run.

#include <Eigen/Core>

#include "core/mesh.hpp"

namespace slidelink {

struct State {
  double t = 0.0;       // [s]
  Eigen::VectorXd q;    // 2(n+1): w_j [m], w'_j [rad] for nodes 0..n; frozen entries are 0
  Eigen::VectorXd qd;   // 2(n+1): material rates [m/s, rad/s]
  MeshStatus mesh;      // status of the current segment
  // Joint values (theta1 [rad], theta2 [rad], L [m]) and their rates: the
  // integrated state of free joints; prescribed ones follow their profiles.
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d pd = Eigen::Vector3d::Zero();
};

// Elastic coordinates of the tip node.
inline double tip_deflection(const State& s) { return s.q[s.q.size() - 2]; }
inline double tip_slope(const State& s) { return s.q[s.q.size() - 1]; }

}  // namespace slidelink
