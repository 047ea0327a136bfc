#include "core/modal.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/assemble.hpp"
#include "core/integrator.hpp"
#include "core/simulate.hpp"

namespace slidelink {

namespace {

using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
using VecL = Eigen::Matrix<long double, Eigen::Dynamic, 1>;

std::optional<LtiSolution> refuse(std::string* why, const std::string& reason) {
  if (why) *why = reason;
  return std::nullopt;
}

}  // namespace

std::optional<LtiSolution> lti_solution(const Model& m, std::string* why) {
  // Time invariance from the profiles: every coefficient of the equations is
  // a function of the joint values and rates (core/kinematics.hpp), constant
  // only when nothing moves.
  if (m.free_joints) return refuse(why, "a joint is force-driven (its motion is part of the solution)");
  if (!is_static(m.slide)) return refuse(why, "the free length changes (slide profile is not static)");
  if (!is_static(m.theta1) || !is_static(m.theta2))
    return refuse(why, "the arm moves (theta1 or theta2 is not static)");
  if (!m.mesh_events.empty()) return refuse(why, "the run has node crossings (more than one mesh segment)");

  LtiSolution sol;
  sol.dofs = m.dofs;
  const State s0 = initial_state(m);
  sol.mesh = s0.mesh;
  if (s0.mesh.active_dofs == 0) {  // beam wholly inside the hub: nothing moves
    sol.offset = m.dofs;
    return sol;
  }

  // The equations exactly as the integrators see them (condensation included).
  Dynamics dyn(m);
  if (!dyn.begin_segment(s0.mesh)) return refuse(why, "singular mass matrix");
  dyn.assemble_at(0.0);
  sol.offset = dyn.offset();
  sol.size = dyn.size();
  sol.condensed = sol.offset - s0.mesh.dof_offset;
  const int N = sol.size;
  const Eigen::MatrixXd M = dyn.system().M.dense(), K = dyn.system().K.dense(),
                        D = dyn.system().D.dense();
  const Eigen::VectorXd f = dyn.system().f.head(N);
  if (D.cwiseAbs().maxCoeff() != 0.0) return refuse(why, "velocity coupling D is nonzero");
  // Coefficients at the end of the run must be the same (belt and braces).
  dyn.assemble_at(m.duration);
  if (dyn.system().K.dense() != K || dyn.system().f.head(N) != f ||
      dyn.system().D.dense().cwiseAbs().maxCoeff() != 0.0 || dyn.system().M.dense() != M)
    return refuse(why, "the assembled coefficients differ between t = 0 and t = duration");
  const double kmax = K.cwiseAbs().maxCoeff();
  if ((K - K.transpose()).cwiseAbs().maxCoeff() > 1e-12 * kmax)
    return refuse(why, "stiffness matrix is not symmetric");

  // The condensed node, for full-state reconstruction (the same map the integrators use).
  if (sol.condensed) sol.X = dyn.condensed_X(), sol.y = dyn.condensed_y();

  // K phi = w^2 M phi in long double (K symmetrized: round-off of the condensation).
  const MatL Ml = M.cast<long double>();
  const MatL Kl = (0.5 * (K + K.transpose())).cast<long double>();
  Eigen::GeneralizedSelfAdjointEigenSolver<MatL> es(Kl, Ml);
  if (es.info() != Eigen::Success) return refuse(why, "generalized eigenproblem failed");
  const VecL lam = es.eigenvalues();
  if (!(lam[0] > 0.0L)) {
    char b[128];
    std::snprintf(b, sizeof b, "stiffness is not positive definite (lowest eigenvalue %.3Lg): no oscillatory modes",
                  lam[0]);
    return refuse(why, b);
  }
  sol.phi = es.eigenvectors();  // phi^T M phi = I
  sol.omega.resize(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) sol.omega[static_cast<size_t>(i)] = std::sqrt(lam[i]);

  // Static part and modal initial conditions from the run's initial state.
  sol.q_static = Kl.llt().solve(f.cast<long double>());
  const VecL q0 = s0.q.segment(sol.offset, N).cast<long double>();
  const VecL v0 = s0.qd.segment(sol.offset, N).cast<long double>();
  sol.a = sol.phi.transpose() * (Ml * (q0 - sol.q_static));
  sol.b = sol.phi.transpose() * (Ml * v0);
  for (int i = 0; i < N; ++i) sol.b[i] /= sol.omega[static_cast<size_t>(i)];
  return sol;
}

void LtiSolution::state(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) const {
  q = Eigen::VectorXd::Zero(dofs);
  qd = Eigen::VectorXd::Zero(dofs);
  if (size == 0) return;
  const long double tl = t;
  VecL qm = q_static, vm = VecL::Zero(size);
  for (int i = 0; i < size; ++i) {
    const long double w = omega[static_cast<size_t>(i)], c = std::cos(w * tl), s = std::sin(w * tl);
    qm += phi.col(i) * (a[i] * c + b[i] * s);
    vm += phi.col(i) * (w * (b[i] * c - a[i] * s));
  }
  q.segment(offset, size) = qm.cast<double>();
  qd.segment(offset, size) = vm.cast<double>();
  if (condensed) {
    const int o = mesh.dof_offset;
    const Eigen::Vector2d qb(q[o + 2], q[o + 3]), vb(qd[o + 2], qd[o + 3]);
    q.segment<2>(o) = y - X * qb;
    qd.segment<2>(o) = -X * vb;
  }
}

double LtiSolution::tip(double t) const {
  if (size == 0) return 0.0;
  const int r = dofs - 2 - offset;
  const long double tl = t;
  long double w_tip = q_static[r];
  for (int i = 0; i < size; ++i) {
    const long double w = omega[static_cast<size_t>(i)];
    w_tip += phi(r, i) * (a[i] * std::cos(w * tl) + b[i] * std::sin(w * tl));
  }
  return static_cast<double>(w_tip);
}

std::optional<TipTrace> exact_lti_tip_trace(const Model& m, double interval, std::string* why) {
  const double t0 = cpu_ms();
  const std::optional<LtiSolution> sol = lti_solution(m, why);
  if (!sol) return std::nullopt;
  TipTrace tr;
  // The sample times of simulate(): t = 0, then min(T, k * interval).
  const double T = m.duration;
  const long n = static_cast<long>(std::floor(T / interval + 1e-9)) + 1;
  tr.t.reserve(static_cast<size_t>(n));
  tr.tip.reserve(static_cast<size_t>(n));
  for (long k = 0; k < n; ++k) {
    const double t = k == 0 ? 0.0 : std::min(T, k * interval);
    tr.t.push_back(t);
    tr.tip.push_back(sol->tip(t));
  }
  tr.result.ok = true;
  tr.result.t_end = T;
  tr.result.stats.segments = 1;
  tr.cpu_ms = cpu_ms() - t0;
  return tr;
}

ModalContent initial_modal_content(const Model& m) {
  ModalContent c;
  const State s0 = initial_state(m);
  const MeshStatus& s = s0.mesh;
  const int N = s.active_dofs;
  if (N == 0) return c;
  BandMatrix M(m.dofs), K(m.dofs);
  assemble_mass(m, s, M);
  assemble_bending(m, s, K);
  const Eigen::MatrixXd Md = M.dense();
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K.dense(), Md);  // phi^T M phi = I
  const Eigen::MatrixXd& phi = es.eigenvectors();
  const Eigen::VectorXd a = phi.transpose() * (Md * s0.q.segment(s.dof_offset, N));
  c.omega = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  c.tip = a.cwiseProduct(phi.row(N - 2).transpose());
  return c;
}

double ModalContent::fastest_above(double fraction) const {
  const double total = std::abs(tip.sum());
  double w = 0.0;
  for (int k = 0; k < tip.size(); ++k)
    if (std::abs(tip[k]) > fraction * total) w = std::max(w, omega[k]);
  return w;
}

}  // namespace slidelink
