#include "core/shape.hpp"

#include <algorithm>
#include <cmath>

namespace slidelink {

ShapePoint shape_at(const Model& m, const Eigen::VectorXd& q, double s, double L) {
  const double l = m.element_length;
  const int n = m.beam.elements;
  const double past_exit = L - m.beam.length + s;  // x1 - L_h
  if (past_exit <= 0.0) return {};
  const int i = std::clamp(static_cast<int>(std::floor(s / l)), 0, n - 1);
  const double x = std::clamp(s - i * l, 0.0, l);
  const Eigen::Vector4d qe = q.segment<4>(2 * i);
  if (!node_free(m, i + 1, L)) return {};
  if (!node_free(m, i, L)) {  // the transition element
    const double eps = node_past_exit(m, i + 1, L);
    const double xe = std::min(past_exit, eps);  // from the exit
    const Eigen::Vector2d qo = qe.tail<2>();
    return {hermite_N(xe, eps).tail<2>().dot(qo), hermite_dN(xe, eps).tail<2>().dot(qo),
            hermite_ddN(xe, eps).tail<2>().dot(qo)};
  }
  return {hermite_N(x, l).dot(qe), hermite_dN(x, l).dot(qe), hermite_ddN(x, l).dot(qe)};
}

Eigen::Vector2d global_point(const Model& m, const Kinematics& k, const Eigen::VectorXd& q,
                             double s, double magnify) {
  const double x1 = k.S + s;
  return k.o + x1 * k.e1 + magnify * shape_at(m, q, s, k.L.q).w * k.e2;
}

}  // namespace slidelink
