#pragma once
// The deformed beam evaluated between nodes with the Hermite shape functions.

#include <Eigen/Core>

#include "core/kinematics.hpp"

namespace slidelink {

struct ShapePoint {
  double w = 0.0;      // transverse elastic displacement [m]
  double slope = 0.0;  // w' [rad]
  double curv = 0.0;   // w'' [1/m]
};

// Elastic shape at material coordinate s in [0, L_t] (0 at the tail) for free
// length L, from nodal q (2(n+1)). Behind the exit it is zero; on the
// transition element it is the Hermite cantilever of length eps clamped at
// the exit, the shape its stiffness assumes; elsewhere the element's Hermite
// interpolation.
ShapePoint shape_at(const Model& m, const Eigen::VectorXd& q, double s, double L);

// Global position of material point s, with the elastic displacement scaled
// by `magnify` (1 = true shape). [m]
Eigen::Vector2d global_point(const Model& m, const Kinematics& k, const Eigen::VectorXd& q,
                             double s, double magnify = 1.0);

}  // namespace slidelink
