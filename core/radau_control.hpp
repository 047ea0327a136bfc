#pragma once
// Radau IIA's step-size control: RADAU5's embedded error estimate of order S
// (with its refinement for stiff components after a rejection), measured on
// the displacements (norm() says why), and Gustafsson's predictive controller.
#include <algorithm>
#include <cmath>

#include "core/integrator.hpp"
#include "core/radau_stages.hpp"
#include "core/radau_tableau.hpp"

namespace slidelink::radau {

// The step's data the estimate reads (N each).
struct StepEnds {
  const double* q0;  // displacements at the step start [m, rad]
  const double* v0;  // velocities there [m/s, rad/s]
  const double* r0;  // f - D v - K q there (= M a) [N ...]
  const double* q1;  // displacements at the step end [m, rad]
};

// The step's operators for the estimate, kinematically driven: the elastic
// M, D, K at the step end and the factored real block E.
struct LinearOps {
  const System& sys;
  const BandMatrix& E;
  bool has_D() const { return sys.has_D; }
  void mass(const double* x, double* y) const { sys.M.multiply(x, y); }
  void damping(const double* x, double* y) const { sys.D.multiply(x, y); }
  void stiffness(const double* x, double* y) const { sys.K.multiply(x, y); }
  void solve(double* x) const { E.solve(x); }
};

template <int S>
class StepControl {
 public:
  StepControl(const SolverDef& sv, int capacity)
      : sv_(sv), err_q_(Eigen::VectorXd::Zero(capacity)), err_v_(err_q_), z_q_(err_q_), mz_v_(err_q_), tmp_(err_q_),
        tmp2_(err_q_) {}

  void begin_segment() { accepted_ = 0, first_ = true; }

  // RADAU5's estimate of the solved step h: e = (u1/h Mbar - J)^-1 (F0 +
  // Mbar sum_i dd_i Z_i / h) with Mbar = diag(I, M), J = [[0, I], [-K, -D]]
  // at the step end, reduced to one N x N band solve: (s^2 M + s D + K) e_q
  // = c_v + (s M + D) c_q, e_v = s e_q - c_q, s = u1 / h. Scaled RMS norm
  // over (q, v): accepted when <= 1.
  double estimate(const Dynamics& dyn, const StageSolver<S>& stages, const Tableau<S>& tb, double h, double mu0,
                  const StepEnds& e) {
    if (!stages.real_block_factored()) return 1e10;
    return estimate(LinearOps{dyn.system(), stages.real_block()}, stages, tb, h, mu0, e, dyn.size());
  }
  // The same on the operators ops (LinearOps, or the bordered ones of free
  // joints): M, D, K products and the real block's solve.
  template <class Ops>
  double estimate(const Ops& ops, const StageSolver<S>& stages, const Tableau<S>& tb, double h, double mu0,
                  const StepEnds& e, int N) {
    const double* acc = stages.acc();
    for (int i = 0; i < N; ++i) {
      double zq = 0.0, zv = 0.0;
      for (int s = 0; s < S; ++s) {
        double dq, dv;
        tb.stage_sums(s, &acc[S * i], dq, dv);
        zq += tb.dd[s] * (tb.c[s] * h * e.v0[i] + h * h * dq);
        zv += tb.dd[s] * h * dv;
      }
      z_q_[i] = zq / h;
      tmp_[i] = zv / h;
    }
    ops.mass(tmp_.data(), mz_v_.data());
    for (int i = 0; i < N; ++i) err_q_[i] = e.v0[i] + z_q_[i], err_v_[i] = e.r0[i] + mz_v_[i];  // c = F0 + Mbar z
    solve_estimate(ops, mu0, N);
    double err = norm(h, e, N);
    if (err >= 1.0 && (first_ || rejected_last_)) {
      // Refinement (RADAU5): F0 replaced by F(t0, y0 + e), linear here:
      // (v0 + e_v, r0 - K e_q - D e_v); tames stiff components the plain
      // estimate overstates.
      ops.stiffness(err_q_.data(), tmp_.data());
      if (ops.has_D()) {
        ops.damping(err_v_.data(), tmp2_.data());
        for (int i = 0; i < N; ++i) tmp_[i] += tmp2_[i];
      }
      for (int i = 0; i < N; ++i) {
        err_q_[i] = e.v0[i] + err_v_[i] + z_q_[i];
        err_v_[i] = e.r0[i] - tmp_[i] + mz_v_[i];
      }
      solve_estimate(ops, mu0, N);
      err = norm(h, e, N);
    }
    return std::isfinite(err) ? err : 1e10;
  }

  // The step to try after step h with error err: the next one if err <= 1
  // (the step is accepted), else the retry of this one.
  double next_step(double h, double err) {
    constexpr double safe = 0.9, facl = 5.0, facr = 1.0 / 8.0;
    constexpr double expo = 1.0 / (S + 1);  // the estimate is of order S
    double quot = std::max(facr, std::min(facl, std::pow(err, expo) / safe));
    double hnew = h / quot;
    if (err > 1.0) {
      const double retry = first_ ? 0.1 * h : hnew;
      rejected_last_ = true;
      return retry;
    }
    // Gustafsson: the error history predicts the next step better than err alone.
    if (accepted_ > 0) {
      double facgus = (h_accepted_ / h) * std::pow(err * err / err_accepted_, expo) / safe;
      facgus = std::max(facr, std::min(facl, facgus));
      quot = std::max(quot, facgus);
      hnew = h / quot;
    }
    h_accepted_ = h;
    err_accepted_ = std::max(1e-2, err);
    ++accepted_;
    if (rejected_last_) hnew = std::min(hnew, h);
    rejected_last_ = first_ = false;
    return hnew;
  }

 private:
  // (err_q_, err_v_) = (c_q, c_v) in, (e_q, e_v) out, through ops' real block.
  template <class Ops>
  void solve_estimate(const Ops& ops, double sg, int N) {
    ops.mass(err_q_.data(), tmp_.data());
    if (ops.has_D()) ops.damping(err_q_.data(), tmp2_.data());
    for (int i = 0; i < N; ++i) tmp_[i] = err_v_[i] + sg * tmp_[i] + (ops.has_D() ? tmp2_[i] : 0.0);
    ops.solve(tmp_.data());
    for (int i = 0; i < N; ++i) {
      const double cq = err_q_[i];
      err_q_[i] = tmp_[i];
      err_v_[i] = sg * tmp_[i] - cq;
    }
  }

  // Scaled RMS norm of (e_q, h e_v) on the displacement scale atol + rtol |q|.
  // The velocity error counts by the displacement it makes over the step:
  // with its own scale, the velocities of the mesh's highest modes (omega
  // times a displacement far below tolerance) would drive the step down to
  // 1/omega_max, which grows with n (docs/integrators.md).
  double norm(double h, const StepEnds& e, int N) const {
    const SolverDef& sv = sv_;
    double sum = 0.0;
    for (int i = 0; i < N; ++i) {
      const double sq = sv.atol + sv.rtol * std::max(std::abs(e.q0[i]), std::abs(e.q1[i]));
      const double evs = h * err_v_[i] / sq;  // the displacement the velocity error makes over the step
      sum += (err_q_[i] / sq) * (err_q_[i] / sq) + evs * evs;
    }
    return std::sqrt(sum / (2.0 * N));
  }

  const SolverDef& sv_;            // tolerances
  Eigen::VectorXd err_q_, err_v_;  // N: error estimate, q and v parts [m, m/s ...]
  Eigen::VectorXd z_q_, mz_v_;     // N: sum_i dd_i Z_i / h, q part and M times the v part
  Eigen::VectorXd tmp_, tmp2_;     // N scratch
  long accepted_ = 0;              // accepted steps in this segment
  bool first_ = true;              // no step of this segment accepted yet
  bool rejected_last_ = false;     // the last trial was rejected
  double h_accepted_ = 0.0;        // the last accepted step [s] (Gustafsson)
  double err_accepted_ = 1e-2;     // and its error
};

}  // namespace slidelink::radau
