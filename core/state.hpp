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
};

// Elastic coordinates of the tip node.
inline double tip_deflection(const State& s) { return s.q[s.q.size() - 2]; }
inline double tip_slope(const State& s) { return s.q[s.q.size() - 1]; }

}  // namespace slidelink
