#pragma once
// Hermite beam element: shape functions and the paper's element matrices
// (eqs. 45-49), integrated by Gauss-Legendre quadrature once per model.
// Local DOF order: [w_1, w'_1, w_2, w'_2]; x in [0, l].

#include <Eigen/Core>
#include <array>

namespace slidelink {

using Mat4 = Eigen::Matrix4d;
using Vec4 = Eigen::Vector4d;
using Mat2 = Eigen::Matrix2d;

// Shape functions and their x-derivatives at local x on an element of length l:
// [1, m, 1, m], [1/m, 1, 1/m, 1], [1/m^2, 1/m, 1/m^2, 1/m]. Inline: the free
// segment evaluates them at every Gauss point of every assembly.
inline Vec4 hermite_N(double x, double l) {
  const double s = x / l, s2 = s * s, s3 = s2 * s;
  return {1.0 - 3.0 * s2 + 2.0 * s3, l * (s - 2.0 * s2 + s3), 3.0 * s2 - 2.0 * s3,
          l * (s3 - s2)};
}

inline Vec4 hermite_dN(double x, double l) {
  const double s = x / l, s2 = s * s;
  return {(-6.0 * s + 6.0 * s2) / l, 1.0 - 4.0 * s + 3.0 * s2, (6.0 * s - 6.0 * s2) / l,
          3.0 * s2 - 2.0 * s};
}

inline Vec4 hermite_ddN(double x, double l) {
  const double s = x / l;
  return {(-6.0 + 12.0 * s) / (l * l), (-4.0 + 6.0 * s) / l, (6.0 - 12.0 * s) / (l * l),
          (6.0 * s - 2.0) / l};
}

// Gauss-Legendre nodes and weights on [0, 1]: n points integrate degree 2n - 1 exactly.
struct QuadratureRule {
  int n = 0;
  std::array<double, 8> x{}, w{};
};
QuadratureRule gauss_legendre_unit(int n);  // n in [1, 8]

struct ElementMatrices {
  double l = 0.0;  // element length [m]
  Mat4 M;    // int rho N^T N                [kg]
  Mat4 K;    // int EI N''^T N''             [N/m]
  Mat4 B;    // int rho N'^T N'              [kg/m^2]
  Mat4 C;    // int rho N'^T N               [kg/m]
  Mat4 ka1;  // int rho (l-x) N'^T N'        [kg/m]
  Mat4 ka2;  // int rho (l^2-x^2) N'^T N'    [kg]
  Mat4 Bn;   // int N'^T N' = B / rho        [1/m]
  Vec4 a;    // int rho N                    [kg]
  Vec4 b;    // int rho N'                   [kg/m]
  Vec4 d;    // int rho x N'                 [kg]
  Vec4 e;    // int rho x N                  [kg m]
};

// Gauss-Legendre with `points` in [1, 8]; 5 is exact for every matrix above.
ElementMatrices element_matrices(double rho, double EI, double l, int points = 5);

// Closed forms, for tests and as a cross-check.
Mat4 mass_closed_form(double rho, double l);
Mat4 stiffness_closed_form(double EI, double l);

// Bending stiffness of the outer node of a transition element whose free part
// is eps long (a cantilever of length eps clamped at the exit). [N/m ...]
Mat2 transition_stiffness(double EI, double eps);
// Its rate d/deps: the bending energy's part in the slide force (core/joint_forces.cpp). [N/m^2 ...]
Mat2 transition_stiffness_rate(double EI, double eps);

}  // namespace slidelink
