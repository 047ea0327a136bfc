#pragma once
// Radau IIA's stage equations for one step and their solve (core/radau.cpp
// describes the method). Unknowns: the stage accelerations A_s of the N
// integrated DOFs, with
//   Q_s = q0 + c_s h v0 + h^2 (a^2)_sj A_j,   V_s = v0 + h a_sj A_j,
//   M_s A_s + D_s V_s + K_s Q_s = f_s          (at t0 + c_s h).
//
// RADAU5's solve: simplified Newton on the matrices frozen at the step end,
// where a = V diag(lambda) V^-1 decouples the S N x N system into one real
// band system mu0^2 M + mu0 D + K and one complex one per conjugate pair,
// mu^2 M + mu D + K (mu = 1 / (h lambda)), all of half-bandwidth 3. The
// equations are linear, so a time-invariant segment converges in one sweep;
// the sweeps that follow only correct for M, D, K, f changing over the step.
// The first node's change, by far the largest, is taken in exactly instead
// (setup_correction). A sweep that still contracts too slowly falls back to
// the coupled system solved directly (interleaved (DOF i, stage s) -> S i + s,
// half-width S (3 + 1) - 1, pivoted band LU): exact, and a few times the cost
// per step (docs/integrators.md).
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>

#include "core/integrator.hpp"
#include "core/radau_border.hpp"
#include "core/radau_tableau.hpp"

namespace slidelink::radau {

using cplx = std::complex<double>;

// The shifts of the transformed blocks for a step h.
template <int S>
struct BlockShifts {
  static constexpr int blocks = Tableau<S>::blocks;
  double mu0;          // u1 / h: the real block is mu0^2 M + mu0 D + K [1/s]
  cplx mu[blocks];     // 1 / (h lambda_k), k >= 1: block k is mu_k^2 M + mu_k D + K [1/s]
  cplx mu2[blocks];    // mu_k^2 as block k's matrix holds it [1/s^2]
  // 1 / (h lambda_k)^2, the factor taking block k's solution back to
  // accelerations: mu2 rounded another way, kept so that results stay those
  // of the reference runs (RADAU5 computes it so too).
  cplx back[blocks];   // [1/s^2]

  BlockShifts(const Tableau<S>& tb, double h) : mu0(tb.u1 / h) {
    for (int k = 1; k < blocks; ++k) {
      mu[k] = 1.0 / (h * tb.lam[k]);
      mu2[k] = cmul(mu[k], mu[k]);
      back[k] = 1.0 / (h * h * tb.lam[k] * tb.lam[k]);
    }
  }
};

// What the stage solve reads of the integrator: the step's start.
struct StepStart {
  double t = 0.0, h = 0.0;  // [s]
  const double* q0 = nullptr;  // N: displacements at t [m, rad]
  const double* v0 = nullptr;  // N: velocities at t [m/s, rad/s]
  const double* a0 = nullptr;  // N: acceleration at t: the guess at a segment start [m/s^2 ...]
  const double* a_last = nullptr;  // N: acceleration at the last step's start (the guess's extrapolation)
  double h_last = 0.0;         // the last accepted step [s]
};

template <int S>
class StageSolver {
 public:
  static constexpr int blocks = Tableau<S>::blocks;

  explicit StageSolver(const Model& m, const Tableau<S>& tb);

  void begin_segment() { has_last_ = false, conv_rate_ = 1.0; }
  // Assembles the stage equations of the step st (at the S stage times) and
  // solves them into acc(). False if every way of solving them failed.
  bool solve(Dynamics& dyn, const BlockShifts<S>& sh, const StepStart& st, RunStats& stats);
  // The same for free joints (core/radau_coupled.hpp): Newton on the
  // nonlinear stage equations. False if it does not converge: the step is
  // retried smaller.
  bool solve_coupled(Dynamics& dyn, const BlockShifts<S>& sh, const StepStart& st, RunStats& stats);
  // The bordered blocks of the last solve_coupled.
  const CoupledBorder<S>& border() const { return border_; }
  // The solved step is accepted: its stage accelerations become last().
  void accept() { acc_last_.swap(acc_), has_last_ = true; }
  // S N, interleaved (S i + s): the stage accelerations of the last solve /
  // of the last accepted step [m/s^2 ...].
  const double* acc() const { return acc_.data(); }
  const double* last() const { return acc_last_.data(); }
  // The real block u1^2/h^2 M + u1/h D + K on the step-end matrices, and
  // whether it factored (the error estimate solves with it too).
  const BandMatrix& real_block() const { return real_; }
  bool real_block_factored() const { return real_ok_; }

 private:
  using MatW = Eigen::Matrix<double, 2 * S, 2 * S>;  // (stage s, first-node DOF al) -> 2 s + al

  void assemble_stages(Dynamics& dyn, const StepStart& st, RunStats& stats);
  bool factor_blocks(const System& sys, const BlockShifts<S>& sh, int n, bool complex_blocks);
  bool newton(const System& sys, const BlockShifts<S>& sh, const StepStart& st, RunStats& stats);
  // RADAU5's simplified Newton loop from the guess in acc_: residual() fills residual_ (stage-major,
  // rhs - operator(A)) from the stage sums, solve_blocks() takes its
  // transform w_real_, w_cplx_ to the block solutions.
  template <class Residual, class SolveBlocks>
  bool sweeps(const BlockShifts<S>& sh, const StepStart& st, RunStats& stats, Residual&& residual,
              SolveBlocks&& solve_blocks);
  void initial_guess(const StepStart& st);
  double newton_update(const BlockShifts<S>& sh, const StepStart& st);
  // The first node's 2 x 2 blocks of M, D, K: of the matrices the blocks are
  // factored on (frozen) and at each stage time (stage[s]).
  struct NodeBlock {
    Eigen::Matrix2d M, D, K;
  };
  static NodeBlock node_block(const System& sys) {
    NodeBlock b;
    for (int al = 0; al < 2; ++al)
      for (int be = 0; be < 2; ++be)
        b.M(al, be) = sys.M(al, be), b.K(al, be) = sys.K(al, be), b.D(al, be) = sys.has_D ? sys.D(al, be) : 0.0;
    return b;
  }
  // bordered: the blocks carry the free joints' border (solve_coupled).
  bool setup_correction(const NodeBlock& frozen, const NodeBlock* stage, const BlockShifts<S>& sh, double h,
                        double threshold, bool bordered);
  void correct(const BlockShifts<S>& sh);
  bool solve_direct(bool has_D, double h);

  const Model& m_;
  const Tableau<S>& tb_;
  int N_ = 0;
  BandMatrix stage_M_[S], stage_D_[S], stage_K_[S];  // N x N: M, D, K at each stage time [kg, kg/s, N/m ...]
  BandMatrix real_;                // N x N real block u1^2/h^2 M + u1/h D + K [N/m ...]
  ComplexBandMatrix cplx_[blocks];  // N x N complex blocks mu^2 M + mu D + K, k >= 1 [N/m ...]
  PivotedBandMatrix coupled_;      // S N x S N coupled stage matrix, interleaved (direct fallback) [kg ...]
  Eigen::VectorXd acc_;            // S N: stage accelerations, interleaved [m/s^2 ...]
  Eigen::VectorXd acc_last_;       // S N: the last accepted step's (initial guess, dense output) [m/s^2 ...]
  Eigen::VectorXd stage_rhs_;      // S N, stage-major: f - D v0 - K (q0 + c h v0) at each stage [N ...]
  Eigen::VectorXd residual_;       // S N, stage-major: Newton residuals [N ...]
  // S N, stage-major: A_s, h^2 (a^2 A)_s, h (a A)_s for the products [m/s^2, m, m/s ...]
  Eigen::VectorXd stage_acc_, stage_dq_, stage_dv_;
  Eigen::VectorXd w_real_;         // N: transformed residual / solution, real block [N ...]
  Eigen::VectorXcd w_cplx_[blocks];  // N: the same, complex blocks (k >= 1) [N ...]
  // Woodbury's first-node correction (setup_correction).
  cplx block_part_[blocks][S][S];  // V[s][k] Vi[k][j]: block k's part of stage j's unit solution at stage s
  MatW node_change_;               // the stage operator's change at the first node over the step-end one [kg ...]
  Eigen::PartialPivLU<MatW> woodbury_;  // I + C W, factored
  Eigen::VectorXd unit_real_[2];   // N: real_^-1 e_0, real_^-1 e_1 [1 / (N/m) ...]
  Eigen::VectorXcd unit_cplx_[blocks][2];  // N: cplx_[k]^-1 e_0, e_1 (k >= 1)
  bool corrected_ = false;         // this step's solve carries the first-node correction
  bool corrected_last_ = false;    // the last Newton solve's corrected_
  bool real_ok_ = false;           // real_ factored
  bool has_last_ = false;          // acc_last_ holds a step of this segment
  double conv_rate_ = 1.0;         // Newton: theta / (1 - theta) of the last sweep (RADAU5's faccon)
  // Free joints: the border of the blocks and the stage states Q_s, V_s.
  CoupledBorder<S> border_;
  Eigen::VectorXd stage_q_, stage_v_;  // N + free: one stage's displacements and velocities [m, m/s ...]
};

template <int S>
StageSolver<S>::StageSolver(const Model& m, const Tableau<S>& tb)
    : m_(m), tb_(tb), real_(m.dofs), coupled_(S * m.dofs, S * (BandMatrix::p + 1) - 1, S * (BandMatrix::p + 1) - 1),
      acc_(Eigen::VectorXd::Zero(S * (m.dofs + m.free_joints))), acc_last_(acc_), stage_rhs_(acc_), residual_(acc_),
      stage_acc_(acc_), stage_dq_(acc_), stage_dv_(acc_), w_real_(Eigen::VectorXd::Zero(m.dofs + m.free_joints)),
      border_(m.coupled ? m.dofs : 0), stage_q_(Eigen::VectorXd::Zero(m.coupled ? m.dofs + 3 : 0)),
      stage_v_(stage_q_) {
  for (int s = 0; s < S; ++s)
    stage_M_[s].reserve(m.dofs), stage_D_[s].reserve(m.dofs), stage_K_[s].reserve(m.dofs);
  for (int k = 1; k < blocks; ++k)
    cplx_[k].reserve(m.dofs), w_cplx_[k] = Eigen::VectorXcd::Zero(m.dofs + m.free_joints);
  for (int k = 0; k < blocks; ++k)
    for (int s = 0; s < S; ++s)
      for (int j = 0; j < S; ++j) block_part_[k][s][j] = tb_.V[s][k] * tb_.Vi[k][j];
  for (int be = 0; be < 2; ++be) {
    unit_real_[be] = Eigen::VectorXd::Zero(m.dofs + m.free_joints);
    for (int k = 1; k < blocks; ++k) unit_cplx_[k][be] = Eigen::VectorXcd::Zero(m.dofs + m.free_joints);
  }
}

template <int S>
bool StageSolver<S>::solve(Dynamics& dyn, const BlockShifts<S>& sh, const StepStart& st, RunStats& stats) {
  N_ = dyn.size();
  assemble_stages(dyn, st, stats);
  const System& sys = dyn.system();  // at the step end
  const StageSolve mode = m_.solver.stage_solve;
  bool ok = factor_blocks(sys, sh, N_, mode != StageSolve::coupled) && mode != StageSolve::coupled;
  const bool can_correct = ok && N_ >= 2 && mode == StageSolve::transformed;
  // Below a 1% change the sweeps converge without the correction, whose
  // cost would not pay there (docs/integrators.md).
  NodeBlock frozen, stage[S];
  if (can_correct) {
    frozen = node_block(sys);
    for (int s = 0; s < S; ++s)
      for (int al = 0; al < 2; ++al)
        for (int be = 0; be < 2; ++be)
          stage[s].M(al, be) = stage_M_[s](al, be), stage[s].K(al, be) = stage_K_[s](al, be),
          stage[s].D(al, be) = sys.has_D ? stage_D_[s](al, be) : 0.0;
  }
  corrected_ = can_correct && setup_correction(frozen, stage, sh, st.h, 1e-2, false);
  bool solved = ok && newton(sys, sh, st, stats);
  if (!solved && can_correct && !corrected_)  // before going direct
    solved = (corrected_ = setup_correction(frozen, stage, sh, st.h, 0.0, false)) && newton(sys, sh, st, stats);
  if (solved) return true;
  ++stats.direct_solves;
  return solve_direct(sys.has_D, st.h);
}

// M, D, K and the right-hand sides f - D v0 - K (q0 + c h v0) at the S stage times.
template <int S>
void StageSolver<S>::assemble_stages(Dynamics& dyn, const StepStart& st, RunStats& stats) {
  const int N = N_;
  for (int s = 0; s < S; ++s) {
    dyn.assemble_at(st.t + tb_.c[s] * st.h, /*factor_mass=*/false);
    ++stats.rhs_evals;
    const System& sys = dyn.system();
    stage_M_[s] = sys.M, stage_K_[s] = sys.K;
    if (sys.has_D) stage_D_[s] = sys.D;
    for (int i = 0; i < N; ++i) stage_dq_[i] = st.q0[i] + tb_.c[s] * st.h * st.v0[i];  // scratch
    dyn.residual(stage_dq_.data(), st.v0, stage_rhs_.data() + s * N);
  }
}

// The transformed blocks on the step-end matrices (the first n DOFs),
// factored: the real one, and the complex ones too if complex_blocks.
template <int S>
bool StageSolver<S>::factor_blocks(const System& sys, const BlockShifts<S>& sh, int n, bool complex_blocks) {
  const int N = n;
  constexpr int p = BandMatrix::p;
  const double mu0 = sh.mu0;
  for (int k = 1; k < blocks; ++k) cplx_[k].reset(N);
  real_.reset(N);
  for (int i = 0; i < N; ++i)
    for (int j = std::max(0, i - p); j <= std::min(N - 1, i + p); ++j) {
      const double Mij = sys.M(i, j), Kij = sys.K(i, j), Dij = sys.has_D ? sys.D(i, j) : 0.0;
      real_(i, j) = mu0 * mu0 * Mij + mu0 * Dij + Kij;
      for (int k = 1; k < blocks; ++k) cplx_[k](i, j) = sh.mu2[k] * Mij + sh.mu[k] * Dij + Kij;
    }
  real_ok_ = real_.factor();
  if (!real_ok_ || !complex_blocks) return real_ok_;
  for (int k = 1; k < blocks; ++k)
    if (!cplx_[k].factor()) return false;
  return true;
}

// Simplified Newton on the transformed system (RADAU5's stopping rule):
// false if it does not converge fast enough, leaving the step to the
// direct solve.
template <int S>
bool StageSolver<S>::newton(const System& sys, const BlockShifts<S>& sh, const StepStart& st, RunStats& stats) {
  const int N = N_;
  const bool has_D = sys.has_D;  // the same at every stage time of a segment
  // Stage residuals R_s = rhs_s - M_s A_s - h D_s a_sj A_j - h^2 K_s (a^2)_sj A_j.
  auto residual = [&] {
    for (int s = 0; s < S; ++s)
      subtract_products(stage_M_[s], &stage_acc_[s * N], stage_K_[s], &stage_dq_[s * N],
                        has_D ? &stage_D_[s] : nullptr, &stage_dv_[s * N], &stage_rhs_[s * N], &residual_[s * N]);
  };
  auto solve_blocks = [&] {
    cplx* wk[blocks - 1];
    for (int k = 1; k < blocks; ++k) wk[k - 1] = w_cplx_[k].data();
    solve_together(real_, w_real_.data(), &cplx_[1], wk, blocks - 1);
    if (corrected_) correct(sh);
  };
  initial_guess(st);
  return sweeps(sh, st, stats, residual, solve_blocks);
}

template <int S>
template <class Residual, class SolveBlocks>
bool StageSolver<S>::sweeps(const BlockShifts<S>& sh, const StepStart& st, RunStats& stats, Residual&& residual,
                            SolveBlocks&& solve_blocks) {
  const int N = N_;
  const SolverDef& sv = m_.solver;
  constexpr double uround = 1e-16;
  constexpr int nit = 7;
  const double fnewt = std::max(10.0 * uround / sv.rtol, std::min(0.03, std::sqrt(sv.rtol)));
  const double h = st.h;
  // The last step's contraction predicts this one's only under the same
  // solve: with the correction switched on or off, start afresh.
  if (corrected_ != corrected_last_) conv_rate_ = 1.0, corrected_last_ = corrected_;
  conv_rate_ = std::pow(std::max(conv_rate_, uround), 0.8);
  double dynold = 0.0, theta = 0.0;
  for (int it = 0; it < nit; ++it) {
    ++stats.newton_iters;
    for (int s = 0; s < S; ++s)
      for (int i = 0; i < N; ++i) {
        double dq, dv;
        tb_.stage_sums(s, &acc_[S * i], dq, dv);
        stage_acc_[s * N + i] = acc_[S * i + s];
        stage_dq_[s * N + i] = h * h * dq;
        stage_dv_[s * N + i] = h * dv;
      }
    residual();
    // dA = V blockdiag(lambda-blocks)^-1 V^-1 R.
    for (int i = 0; i < N; ++i) {
      cplx wc[blocks];
      tb_.to_blocks(&residual_[i], N, w_real_[i], wc);
      for (int k = 1; k < blocks; ++k) w_cplx_[k][i] = wc[k];
    }
    solve_blocks();
    const double dyno = newton_update(sh, st);
    if (!std::isfinite(dyno)) return false;
    if (it > 0) {
      theta = dyno / dynold;
      if (theta >= 0.99) return false;
      conv_rate_ = theta / (1.0 - theta);
      if (conv_rate_ * dyno * std::pow(theta, nit - 1 - it) / fnewt >= 1.0) return false;
    }
    dynold = std::max(dyno, uround);
    if (conv_rate_ * dyno <= fnewt) return true;
  }
  return false;
}

// The block solutions back-transformed and added to acc_; returns the
// update's scaled RMS size (on the displacements h^2 dA make).
template <int S>
double StageSolver<S>::newton_update(const BlockShifts<S>& sh, const StepStart& st) {
  const int N = N_;
  const SolverDef& sv = m_.solver;
  const double h = st.h;
  double dyno = 0.0;
  for (int i = 0; i < N; ++i) {
    const double sq = sv.atol + sv.rtol * std::abs(st.q0[i]);
    cplx xc[blocks];
    for (int k = 1; k < blocks; ++k) xc[k] = cmul(sh.back[k], w_cplx_[k][i]);
    double d[S];
    tb_.from_blocks(sh.mu0 * sh.mu0 * w_real_[i], xc, d);
    for (int s = 0; s < S; ++s) {
      acc_[S * i + s] += d[s];
      const double e = h * h * d[s] / sq;
      dyno += e * e;
    }
  }
  return std::sqrt(dyno / (S * N));
}

// The first node's correction. Over a step the stage matrices differ from
// the step-end ones that the transformed blocks are built on, by far the
// most in the first integrated node: the transition element's stiffness
// goes as 1/eps^3 and its free length eps moves with the beam. Left to the
// Newton sweeps that variation stalls them (most steps then fall back to the
// direct solve; docs/integrators.md), so it is taken into the solve exactly:
// with U the 2S unknowns (stage s, DOF 0 or 1) and C the change of the
// stage operator on them, (P + U C U^T) x = R is solved by Woodbury,
//   x = P^-1 (R - U y),  (I + C W) y = C U^T P^-1 R,  W = U^T P^-1 U,
// and P^-1 U needs only two unit solves per block. The rest of the
// variation (axial force, spin) is smooth and left to the sweeps.
// Returns false when that change is below `threshold` of the frozen operator there.
template <int S>
bool StageSolver<S>::setup_correction(const NodeBlock& fz, const NodeBlock* stage, const BlockShifts<S>& sh, double h,
                                      double threshold, bool bordered) {
  double frozen = 0.0, change = 0.0;
  for (int s = 0; s < S; ++s) {
    double sa = 0.0, sa2 = 0.0;
    for (int j = 0; j < S; ++j) sa += std::abs(tb_.a[s][j]), sa2 += std::abs(tb_.a2[s][j]);
    for (int al = 0; al < 2; ++al)
      for (int be = 0; be < 2; ++be) {
        const double dM = stage[s].M(al, be) - fz.M(al, be), dK = stage[s].K(al, be) - fz.K(al, be);
        const double dD = stage[s].D(al, be) - fz.D(al, be);
        frozen = std::max(frozen, std::abs(fz.M(al, be)) + h * sa * std::abs(fz.D(al, be)) +
                                      h * h * sa2 * std::abs(fz.K(al, be)));
        change = std::max(change, std::abs(dM) + h * sa * std::abs(dD) + h * h * sa2 * std::abs(dK));
        for (int j = 0; j < S; ++j)
          node_change_(2 * s + al, 2 * j + be) =
              (s == j ? dM : 0.0) + h * tb_.a[s][j] * dD + h * h * tb_.a2[s][j] * dK;
      }
  }
  if (!(change > threshold * frozen)) return false;
  const int N = N_;
  for (int be = 0; be < 2; ++be) {
    unit_real_[be].head(N).setZero();
    unit_real_[be][be] = 1.0;
    if (bordered) border_.solve_real(real_, sh.mu0, unit_real_[be].data());
    else real_.solve(unit_real_[be].data());
    for (int k = 1; k < blocks; ++k) {
      unit_cplx_[k][be].head(N).setZero();
      unit_cplx_[k][be][be] = 1.0;
      if (bordered) border_.solve_cplx(k, cplx_[k], sh.mu[k], unit_cplx_[k][be].data());
      else cplx_[k].solve(unit_cplx_[k][be].data());
    }
  }
  // W: the unit solution for (j, be), back-transformed, at (s, al).
  double xr[2][2];
  cplx xc[blocks][2][2];  // the blocks' (al, be) entries of their inverses, scaled back to accelerations
  for (int al = 0; al < 2; ++al)
    for (int be = 0; be < 2; ++be) {
      xr[al][be] = sh.mu0 * sh.mu0 * unit_real_[be][al];
      for (int k = 1; k < blocks; ++k) xc[k][al][be] = 2.0 * sh.back[k] * unit_cplx_[k][be][al];
    }
  MatW W;
  for (int s = 0; s < S; ++s)
    for (int j = 0; j < S; ++j)
      for (int al = 0; al < 2; ++al)
        for (int be = 0; be < 2; ++be) {
          double w = block_part_[0][s][j].real() * xr[al][be];
          for (int k = 1; k < blocks; ++k) w += (block_part_[k][s][j] * xc[k][al][be]).real();
          W(2 * s + al, 2 * j + be) = w;
        }
  woodbury_.compute(MatW::Identity() + node_change_ * W);
  return true;
}

// Woodbury's correction on the block solutions w_real_, w_cplx_
// (transformed space): subtract the block solutions of V^-1 U y.
template <int S>
void StageSolver<S>::correct(const BlockShifts<S>& sh) {
  // U^T P^-1 R: the back-transformed solution at (s, DOF 0, 1). Tableau::
  // from_blocks with its products in another order: reordering them changes
  // the rounding and, through the step-size control, the step sequence.
  Eigen::Matrix<double, 2 * S, 1> g;
  for (int s = 0; s < S; ++s)
    for (int al = 0; al < 2; ++al) {
      double d = sh.mu0 * sh.mu0 * tb_.V[s][0].real() * w_real_[al];
      for (int k = 1; k < blocks; ++k) d += 2.0 * (tb_.V[s][k] * sh.back[k] * w_cplx_[k][al]).real();
      g[2 * s + al] = d;
    }
  const Eigen::Matrix<double, 2 * S, 1> y = woodbury_.solve(node_change_ * g);
  const int N = N_;
  for (int be = 0; be < 2; ++be) {
    double yr;
    cplx yc[blocks];
    tb_.to_blocks(&y[be], 2, yr, yc);
    for (int i = 0; i < N; ++i) w_real_[i] -= yr * unit_real_[be][i];
    for (int k = 1; k < blocks; ++k)
      for (int i = 0; i < N; ++i) w_cplx_[k][i] -= yc[k] * unit_cplx_[k][be][i];
  }
}

// Stage accelerations extrapolated from the last step's collocation
// polynomial of a (through a at its start and its stages); a0 at a segment start.
template <int S>
void StageSolver<S>::initial_guess(const StepStart& st) {
  const int N = N_;
  if (!has_last_) {
    for (int i = 0; i < N; ++i)
      for (int s = 0; s < S; ++s) acc_[S * i + s] = st.a0[i];
    return;
  }
  double x[S + 1], w[S][S + 1];
  x[0] = 0.0;
  for (int j = 0; j < S; ++j) x[j + 1] = tb_.c[j];
  for (int s = 0; s < S; ++s) {
    const double xs = 1.0 + tb_.c[s] * st.h / st.h_last;
    for (int j = 0; j <= S; ++j) {
      double l = 1.0;
      for (int m = 0; m <= S; ++m)
        if (m != j) l *= (xs - x[m]) / (x[j] - x[m]);
      w[s][j] = l;
    }
  }
  for (int i = 0; i < N; ++i) {
    const double* Ap = &acc_last_[S * i];
    for (int s = 0; s < S; ++s) {
      double g = w[s][0] * st.a_last[i];
      for (int j = 0; j < S; ++j) g += w[s][j + 1] * Ap[j];
      acc_[S * i + s] = g;
    }
  }
}

// The coupled S N x S N stage system, interleaved, solved exactly.
template <int S>
bool StageSolver<S>::solve_direct(bool has_D, double h) {
  const int N = N_;
  constexpr int p = BandMatrix::p;
  coupled_.reset(S * N);
  for (int s = 0; s < S; ++s) {
    for (int i = 0; i < N; ++i) acc_[S * i + s] = stage_rhs_[s * N + i];
    for (int i = 0; i < N; ++i)
      for (int k = std::max(0, i - p); k <= std::min(N - 1, i + p); ++k) {
        const double Mik = stage_M_[s](i, k), Kik = stage_K_[s](i, k), Dik = has_D ? stage_D_[s](i, k) : 0.0;
        for (int j = 0; j < S; ++j)
          coupled_(S * i + s, S * k + j) = (s == j ? Mik : 0.0) + h * tb_.a[s][j] * Dik + h * h * tb_.a2[s][j] * Kik;
      }
  }
  if (!coupled_.factor()) return false;
  coupled_.solve(acc_.data());
  return true;
}

}  // namespace slidelink::radau
