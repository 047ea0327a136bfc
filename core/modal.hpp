#pragma once
// Exact time reference for linear time-invariant runs (issue 4): when the
// arm holds still and the free length is fixed (slide, theta1, theta2 all
// static), one mesh segment covers the whole run and the equations the
// integrators step, M qdd + D qd + K q = f (core/integrator.hpp Dynamics,
// quasi-static condensation included), have constant coefficients. With
// D = 0 the solution is modal superposition: K phi = w^2 M phi (dense
// generalized symmetric eigenproblem, solved in long double),
// q(t) = q_s + sum_i phi_i (a_i cos w_i t + b_i sin w_i t), q_s = K^-1 f,
// from the run's own initial state (core/simulate.hpp initial_state). This is
// the exact solution of the same discrete system at the same n, to round-off:
// a time-integration reference that costs nothing however long the run.
//
// Anything else is refused (std::nullopt, with the reason): a moving joint,
// node crossings, nonzero D, a non-symmetric K, a stiffness that is not
// positive definite (no oscillatory modes), or coefficients that differ
// between t = 0 and t = duration.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/convergence.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace slidelink {

struct LtiSolution {
  MeshStatus mesh;                  // the one segment's status (at t = 0)
  int offset = 0, size = 0;         // integrated DOFs: global [offset, offset + size)
  int condensed = 0;                // 2 with a quasi-static transition node, else 0
  std::vector<long double> omega;   // modal frequencies, ascending [rad/s]
  Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic> phi;  // size x size, M-orthonormal
  Eigen::Matrix<long double, Eigen::Dynamic, 1> q_static;          // K^-1 f [m, rad]
  Eigen::Matrix<long double, Eigen::Dynamic, 1> a, b;              // modal cos / sin amplitudes
  Eigen::Matrix2d X = Eigen::Matrix2d::Zero();                     // condensed node: q_o = y - X q_b
  Eigen::Vector2d y = Eigen::Vector2d::Zero();
  int dofs = 0;                     // 2 (n + 1)

  // Full-size q, qd (2(n+1)) at time t, frozen entries zero; a condensed
  // node is reconstructed as the integrators do (q_o = y - X q_b, qd_o = -X qd_b).
  void state(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) const;
  // Tip deflection q[2n] at t. [m]
  double tip(double t) const;
};

// The modal solution of m, or nullopt (reason in *why when given).
std::optional<LtiSolution> lti_solution(const Model& m, std::string* why = nullptr);

// The tip deflection at the sample times of tip_trace(m, interval)
// (t_k = min(duration, k * interval), t = 0 included), from lti_solution();
// result.ok, result.t_end = duration, stats all zero. nullopt when refused.
std::optional<TipTrace> exact_lti_tip_trace(const Model& m, double interval, std::string* why = nullptr);

// The initial state resolved into the bending modes of the mesh at t = 0
// (held beam, M-orthonormal phi_k): q(0) = sum_k a_k phi_k, a_k = phi_k^T M q(0).
// An accurate run follows every mode whose part of the tip is above its
// tip error E, so the fastest such mode sets the steps an integrator held
// to E needs. From the static tip-load shape the part of cantilever mode k
// is 12 / (beta_k L)^4 of the tip deflection: above E up to a frequency
// that does not depend on n, which a coarse mesh lacks (fig07 at 1e-6 of
// peak: 14.4k rad/s; the n = 4 mesh's top mode is at 924). Dense: for
// `info` and tests.
struct ModalContent {
  Eigen::VectorXd omega;  // N: frequencies, ascending [rad/s]
  Eigen::VectorXd tip;    // N: a_k phi_k(tip), each mode's part of the initial tip deflection (they sum to it) [m]
  // The fastest mode whose |tip part| exceeds `fraction` of the initial tip deflection [rad/s]; 0 if none.
  double fastest_above(double fraction) const;
};
ModalContent initial_modal_content(const Model& m);

}  // namespace slidelink
