#pragma once
// Radau IIA with free joints (docs/coupled-dynamics.md section 7): the
// stage equations are nonlinear in the state (the arm's configuration sets
// the beam's loads, the beam's motion the joints' torques). Simplified
// Newton on them, RADAU5's way: each sweep evaluates the S stage residuals
// exactly (Dynamics::coupled_residual: one assembly and one rigid-row
// evaluation per stage) and solves with the step-end iteration matrix, the
// coupled mass matrix with the elastic D, K and the PD gains, transformed
// into its real and complex blocks, each the banded elastic block bordered
// by the free joints (core/radau_border.hpp). The terms the matrix leaves
// out (the rigid rows' dependence on q, v, the elastic rows' on p, p', M_c's
// on the state) make the sweeps converge linearly; RADAU5's rate test
// stops them, and a step whose sweeps do not converge is retried at half size.
#include "core/radau_border.hpp"
#include "core/radau_control.hpp"
#include "core/radau_stages.hpp"

namespace slidelink::radau {

template <int S>
bool StageSolver<S>::solve_coupled(Dynamics& dyn, const BlockShifts<S>& sh, const StepStart& st, RunStats& stats) {
  const int N = N_ = dyn.size(), Ne = dyn.elastic_size();
  const double h = st.h;
  // The iteration matrix at the step end, from the guess's state there
  // (the guess is also where the sweeps start).
  initial_guess(st);
  for (int i = 0; i < N; ++i) {
    double dq, dv;
    tb_.stage_sums(S - 1, &acc_[S * i], dq, dv);
    stage_q_[i] = st.q0[i] + h * st.v0[i] + h * h * dq;
    stage_v_[i] = st.v0[i] + h * dv;
  }
  dyn.accelerations(st.t + h, stage_q_.data(), stage_v_.data(), w_real_.data());  // w_real_: scratch
  // D, K there at the solved accelerations (the coupled solve's last
  // assembly was at a unit acceleration of one free joint).
  dyn.coupled_residual(st.t + h, stage_q_.data(), stage_v_.data(), w_real_.data(), stage_rhs_.data());
  stats.rhs_evals += 2;
  if (!factor_blocks(dyn.system(), sh, Ne, true)) return false;
  if (!border_.build(m_, dyn, sh, real_, cplx_)) return false;
  // The first node's change over the step (a node just released: EI/eps^3)
  // taken in exactly, as for kinematic runs (StageSolver::setup_correction),
  // from the stage matrices of the first sweep.
  const NodeBlock frozen = node_block(dyn.system());
  NodeBlock stage[S];
  const bool can_correct = Ne >= 2 && m_.solver.stage_solve == StageSolve::transformed;
  bool first = true;
  // R_s = -(coupled residual at stage s): the elastic rows' M A - r, the free
  // rows' Q - tau.
  auto residual = [&] {
    for (int s = 0; s < S; ++s) {
      const double cs = tb_.c[s];
      for (int i = 0; i < N; ++i) {
        stage_q_[i] = st.q0[i] + cs * h * st.v0[i] + stage_dq_[s * N + i];
        stage_v_[i] = st.v0[i] + stage_dv_[s * N + i];
      }
      double* R = &residual_[s * N];
      dyn.coupled_residual(st.t + cs * h, stage_q_.data(), stage_v_.data(), &stage_acc_[s * N], R);
      for (int i = 0; i < N; ++i) R[i] = -R[i];
      if (first && can_correct) stage[s] = node_block(dyn.system());
    }
    stats.rhs_evals += S;
  };
  auto solve_blocks = [&] {
    if (first) corrected_ = can_correct && setup_correction(frozen, stage, sh, h, 1e-2, true), first = false;
    border_.solve_real(real_, sh.mu0, w_real_.data());
    for (int k = 1; k < blocks; ++k) border_.solve_cplx(k, cplx_[k], sh.mu[k], w_cplx_[k].data());
    if (corrected_) correct(sh);
  };
  return sweeps(sh, st, stats, residual, solve_blocks);
}

// The estimate's operators with free joints: the bordered M_c, D_c, K_c
// and the bordered real block.
template <int S>
struct CoupledOps {
  const System& sys;
  const CoupledBorder<S>& border;
  const BandMatrix& E;
  double mu0;
  bool has_D() const { return true; }  // the PD gains' kd, whatever the beam's D
  void mass(const double* x, double* y) const { border.mass(sys, x, y); }
  void damping(const double* x, double* y) const { border.damping(sys, x, y); }
  void stiffness(const double* x, double* y) const { border.stiffness(sys, x, y); }
  void solve(double* x) const { border.solve_real(E, mu0, x); }
};

}  // namespace slidelink::radau
