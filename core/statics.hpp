#pragma once
// Static and modal analysis at a frozen instant: the initial static shape and
// natural frequencies (for `info` and for tests against beam theory).

#include <Eigen/Core>

#include "core/kinematics.hpp"
#include "core/mesh.hpp"

namespace slidelink {

// Static deflection under a tip force P on the mesh status `s`: q of size 2(n+1). [m, rad]
Eigen::VectorXd static_tip_load(const Model& m, const MeshStatus& s, double P);

// Lowest `count` natural frequencies [rad/s] of the free part at free length L.
// With `k` given, the stiffness includes the symmetric part of the motion-
// induced terms at that instant (geometric stiffening, spin softening);
// otherwise bending only.
Eigen::VectorXd natural_frequencies(const Model& m, double L, int count,
                                    const Kinematics* k = nullptr);

}  // namespace slidelink
