// Radau IIA, three stages, order 5, L-stable (Hairer & Wanner, "RADAU5"),
// for M a + D v + K q = f. The equations are linear in the state, so the
// stage equations are solved exactly, in one banded solve per step: no
// Newton iteration, and the time-varying M, D, K, f are assembled at each
// stage time. L-stability is the point: the transition element's stiff
// mode (EI/eps^3) no longer bounds the step as it does dopri5's, and the
// order is 5 where generalized-alpha's is 2.
//
// Unknowns: the stage accelerations A_s (s = 1..3) of the active DOFs,
// interleaved (DOF i, stage s) -> 3 i + s so that the coupled system keeps
// a band (half-width 3 (3 + 1) - 1 = 11). With y = (q, v) and the Radau
// matrix a,
//   Q_s = q0 + c_s h v0 + h^2 (a^2)_sj A_j,   V_s = v0 + h a_sj A_j,
//   M_s A_s + D_s V_s + K_s Q_s = f_s          (at t0 + c_s h),
// the same as Radau IIA on the first-order form. The method is stiffly
// accurate (c_3 = 1): the step end is stage 3.
//
// Step size: RADAU5's embedded third-order error estimate (with the
// refinement for stiff components after a rejection), measured on the
// displacements (norm() says why), and Gustafsson's predictive controller.
// Dense output: quintic Hermite on q through q, v, a at both ends (a at the
// end is stage 3, consistent with the equations).
#include <cmath>
#include <cstdio>

#include "core/integrator.hpp"

namespace slidelink {

namespace {

const double kS6 = std::sqrt(6.0);
const double kC[3] = {(4.0 - kS6) / 10.0, (4.0 + kS6) / 10.0, 1.0};
const double kA[3][3] = {{(88.0 - 7.0 * kS6) / 360.0, (296.0 - 169.0 * kS6) / 1800.0, (-2.0 + 3.0 * kS6) / 225.0},
                         {(296.0 + 169.0 * kS6) / 1800.0, (88.0 + 7.0 * kS6) / 360.0, (-2.0 - 3.0 * kS6) / 225.0},
                         {(16.0 - kS6) / 36.0, (16.0 + kS6) / 36.0, 1.0 / 9.0}};
// Error estimate (RADAU5): u1 = 1 / gamma0, the real eigenvalue of a^-1; dd the weights on the stage increments.
const double kU1 = 30.0 / (6.0 + std::cbrt(81.0) - std::cbrt(9.0));
const double kDD[3] = {-(13.0 + 7.0 * kS6) / 3.0, (-13.0 + 7.0 * kS6) / 3.0, -1.0 / 3.0};

class Radau5 final : public Integrator {
 public:
  explicit Radau5(const Model& m)
      : m_(m), dyn_(m), S_(3 * m.dofs, 3 * (BandMatrix::p + 1) - 1, 3 * (BandMatrix::p + 1) - 1), E_(m.dofs),
        b_(Eigen::VectorXd::Zero(3 * m.dofs)), q0_(Eigen::VectorXd::Zero(m.dofs)), v0_(q0_), a0_(q0_),
        r0_(q0_), q1_(q0_), v1_(q0_), a1_(q0_), qa_(q0_), va_(q0_), aa_(q0_), eq_(q0_), ev_(q0_),
        zq_(q0_), mzv_(q0_), tmp_(q0_), tmp2_(q0_) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        aa_c_[i][j] = 0.0;
        for (int k = 0; k < 3; ++k) aa_c_[i][j] += kA[i][k] * kA[k][j];
      }
  }

  StepOutcome begin_segment(const State& s, double t_end) override {
    t_ = s.t;
    t_end_ = t_end;
    if (!dyn_.begin_segment(s.mesh)) return {false, "singular mass matrix"};
    N_ = dyn_.size();
    naccpt_ = 0;
    first_ = true;
    const int off = dyn_.offset();
    for (int i = 0; i < N_; ++i) q0_[i] = s.q[off + i], v0_[i] = s.qd[off + i];
    if (N_ > 0) {
      // The true acceleration of the new segment, and F0 for the error estimate.
      dyn_.assemble_at(t_);
      ++stats_.rhs_evals;
      dyn_.residual(q0_.data(), v0_.data(), r0_.data());
      for (int i = 0; i < N_; ++i) a0_[i] = r0_[i];
      dyn_.solve_mass(a0_.data());
      if (h_ <= 0.0) h_ = m_.solver.dt > 0.0 ? m_.solver.dt : 1e-3;
    }
    return {};
  }

  StepOutcome step(State& s) override {
    const int off = dyn_.offset();
    if (N_ == 0) {
      t0_ = t_;
      h_last_ = t_end_ - t_;
      t_ = s.t = t_end_;
      record_step(h_last_);
      return {};
    }
    const SolverDef& sv = m_.solver;
    for (;;) {
      double h = 0.0;
      if (std::string why = trial_step(sv, t_, t_end_, h_, h); !why.empty()) return {false, why};
      if (!solve_stages(h)) return {false, "singular stage matrix (radau5)"};
      const double err = estimate_error(h);

      constexpr double safe = 0.9, facl = 5.0, facr = 1.0 / 8.0;
      double quot = std::max(facr, std::min(facl, std::pow(err, 0.25) / safe));
      double hnew = h / quot;
      if (err <= 1.0) {
        // Gustafsson: the error history predicts the next step better than err alone.
        if (naccpt_ > 0) {
          double facgus = (hacc_ / h) * std::pow(err * err / erracc_, 0.25) / safe;
          facgus = std::max(facr, std::min(facl, facgus));
          quot = std::max(quot, facgus);
          hnew = h / quot;
        }
        hacc_ = h;
        erracc_ = std::max(1e-2, err);
        ++naccpt_;
        if (rejected_last_) hnew = std::min(hnew, h);
        rejected_last_ = first_ = false;

        t0_ = t_;
        h_last_ = h;
        t_ = (h == t_end_ - t_) ? t_end_ : t_ + h;
        for (int i = 0; i < N_; ++i) {
          qa_[i] = q0_[i], va_[i] = v0_[i], aa_[i] = a0_[i];
          q0_[i] = q1_[i], v0_[i] = v1_[i], a0_[i] = a1_[i];
        }
        dyn_.residual(q0_.data(), v0_.data(), r0_.data());  // F0 of the next step (last assembly: t_)
        // A step cut short by the segment end may shrink the proposal, not grow it.
        if (h >= h_ || hnew < h_) h_ = hnew;
        for (int i = 0; i < N_; ++i) s.q[off + i] = q0_[i], s.qd[off + i] = v0_[i];
        s.t = t_;
        dyn_.reconstruct(s.t, s.q, s.qd);
        record_step(h);
        return {};
      }
      ++stats_.rejected;
      h_ = first_ ? 0.1 * h : hnew;
      rejected_last_ = true;
    }
  }

  void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) override {
    q.setZero();
    qd.setZero();
    const int off = dyn_.offset();
    const double h = h_last_, th = h > 0.0 ? (t - t0_) / h : 1.0;
    const double t2 = th * th, t3 = t2 * th, t4 = t3 * th, t5 = t4 * th;
    // Quintic Hermite basis (value, slope, curvature at 0; curvature, slope, value at 1) and d/dtheta.
    const double H0 = 1 - 10 * t3 + 15 * t4 - 6 * t5, H1 = th - 6 * t3 + 8 * t4 - 3 * t5;
    const double H2 = 0.5 * (t2 - 3 * t3 + 3 * t4 - t5), H3 = 0.5 * (t3 - 2 * t4 + t5);
    const double H4 = -4 * t3 + 7 * t4 - 3 * t5, H5 = 10 * t3 - 15 * t4 + 6 * t5;
    const double D0 = -30 * t2 + 60 * t3 - 30 * t4, D1 = 1 - 18 * t2 + 32 * t3 - 15 * t4;
    const double D2 = 0.5 * (2 * th - 9 * t2 + 12 * t3 - 5 * t4), D3 = 0.5 * (3 * t2 - 8 * t3 + 5 * t4);
    const double D4 = -12 * t2 + 28 * t3 - 15 * t4, D5 = -D0;
    for (int i = 0; i < N_; ++i) {
      q[off + i] = H0 * qa_[i] + H1 * h * va_[i] + H2 * h * h * aa_[i] + H3 * h * h * a0_[i] +
                   H4 * h * v0_[i] + H5 * q0_[i];
      qd[off + i] = h > 0.0 ? (D0 * qa_[i] + D1 * h * va_[i] + D2 * h * h * aa_[i] + D3 * h * h * a0_[i] +
                               D4 * h * v0_[i] + D5 * q0_[i]) / h
                            : v0_[i];
    }
    dyn_.reconstruct(t, q, qd);
  }

 private:
  // profiles -> assemble (at the three stage times) -> solve: the stage
  // accelerations into b_, the step end into q1_, v1_, a1_.
  bool solve_stages(double h) {
    const int N = N_;
    constexpr int p = BandMatrix::p;
    S_.reset(3 * N);
    for (int s = 0; s < 3; ++s) {
      dyn_.assemble_at(t_ + kC[s] * h, /*factor_mass=*/false);
      ++stats_.rhs_evals;
      const System& sys = dyn_.system();
      for (int i = 0; i < N; ++i) tmp_[i] = q0_[i] + kC[s] * h * v0_[i];
      dyn_.residual(tmp_.data(), v0_.data(), tmp2_.data());  // f - D v0 - K (q0 + c h v0)
      for (int i = 0; i < N; ++i) b_[3 * i + s] = tmp2_[i];
      for (int i = 0; i < N; ++i)
        for (int k = std::max(0, i - p); k <= std::min(N - 1, i + p); ++k) {
          const double Mik = sys.M(i, k), Kik = sys.K(i, k), Dik = sys.has_D ? sys.D(i, k) : 0.0;
          for (int j = 0; j < 3; ++j)
            S_(3 * i + s, 3 * k + j) = (s == j ? Mik : 0.0) + h * kA[s][j] * Dik + h * h * aa_c_[s][j] * Kik;
        }
    }
    if (!S_.factor()) return false;
    S_.solve(b_.data());
    for (int i = 0; i < N; ++i) {
      const double* A = &b_[3 * i];
      q1_[i] = q0_[i] + h * v0_[i] + h * h * (aa_c_[2][0] * A[0] + aa_c_[2][1] * A[1] + aa_c_[2][2] * A[2]);
      v1_[i] = v0_[i] + h * (kA[2][0] * A[0] + kA[2][1] * A[1] + kA[2][2] * A[2]);
      a1_[i] = A[2];
    }
    return true;
  }

  // RADAU5's estimate: e = (u1/h Mbar - J)^-1 (F0 + Mbar sum_i dd_i Z_i / h)
  // with Mbar = diag(I, M), J = [[0, I], [-K, -D]] at the step end, reduced
  // to one N x N band solve: (s^2 M + s D + K) e_q = c_v + (s M + D) c_q,
  // e_v = s e_q - c_q, s = u1 / h. Scaled RMS norm over (q, v).
  double estimate_error(double h) {
    const int N = N_;
    const System& sys = dyn_.system();  // assembled at the step end (c_3 = 1)
    const double sg = kU1 / h;
    for (int i = 0; i < N; ++i) {
      const double* A = &b_[3 * i];
      double zq = 0.0, zv = 0.0;
      for (int s = 0; s < 3; ++s) {
        const double Zq = kC[s] * h * v0_[i] + h * h * (aa_c_[s][0] * A[0] + aa_c_[s][1] * A[1] + aa_c_[s][2] * A[2]);
        const double Zv = h * (kA[s][0] * A[0] + kA[s][1] * A[1] + kA[s][2] * A[2]);
        zq += kDD[s] * Zq;
        zv += kDD[s] * Zv;
      }
      zq_[i] = zq / h;
      tmp_[i] = zv / h;
    }
    sys.M.multiply(tmp_.data(), mzv_.data());
    for (int i = 0; i < N; ++i) eq_[i] = v0_[i] + zq_[i], ev_[i] = r0_[i] + mzv_[i];  // c = F0 + Mbar z
    E_.reset(N);
    constexpr int p = BandMatrix::p;
    for (int i = 0; i < N; ++i)
      for (int k = std::max(0, i - p); k <= std::min(N - 1, i + p); ++k)
        E_(i, k) = sg * sg * sys.M(i, k) + sys.K(i, k) + (sys.has_D ? sg * sys.D(i, k) : 0.0);
    if (!E_.factor()) return 1e10;
    solve_estimate(sg);
    double err = norm(h);
    if (err >= 1.0 && (first_ || rejected_last_)) {
      // Refinement (RADAU5): F0 replaced by F(t0, y0 + e), linear here:
      // (v0 + e_v, r0 - K e_q - D e_v); tames stiff components the plain
      // estimate overstates.
      sys.K.multiply(eq_.data(), tmp_.data());
      if (sys.has_D) {
        sys.D.multiply(ev_.data(), tmp2_.data());
        for (int i = 0; i < N; ++i) tmp_[i] += tmp2_[i];
      }
      for (int i = 0; i < N; ++i) {
        eq_[i] = v0_[i] + ev_[i] + zq_[i];
        ev_[i] = r0_[i] - tmp_[i] + mzv_[i];
      }
      solve_estimate(sg);
      err = norm(h);
    }
    return std::isfinite(err) ? err : 1e10;
  }

  // (eq_, ev_) = (c_q, c_v) in, (e_q, e_v) out, E_ factored.
  void solve_estimate(double sg) {
    const int N = N_;
    const System& sys = dyn_.system();
    sys.M.multiply(eq_.data(), tmp_.data());
    if (sys.has_D) sys.D.multiply(eq_.data(), tmp2_.data());
    for (int i = 0; i < N; ++i) tmp_[i] = ev_[i] + sg * tmp_[i] + (sys.has_D ? tmp2_[i] : 0.0);
    E_.solve(tmp_.data());
    for (int i = 0; i < N; ++i) {
      const double cq = eq_[i];
      eq_[i] = tmp_[i];
      ev_[i] = sg * tmp_[i] - cq;
    }
  }

  // Scaled RMS norm of (e_q, h e_v) on the displacement scale atol + rtol |q|.
  // The velocity error counts by the displacement it makes over the step:
  // with its own scale, the velocities of the mesh's highest modes (omega
  // times a displacement far below tolerance) drive the step down to
  // 1/omega_max, which grows with n (fig04, n = 32, rtol 1e-4: 208k steps
  // and 1.4e-6 of peak that way, 948 steps and 1.1e-3 this way; at n = 4
  // both need ~15k steps for 1e-6 of peak).
  double norm(double h) const {
    const SolverDef& sv = m_.solver;
    double e = 0.0;
    for (int i = 0; i < N_; ++i) {
      const double sq = sv.atol + sv.rtol * std::max(std::abs(q0_[i]), std::abs(q1_[i]));
      const double evs = h * ev_[i] / sq;  // the displacement the velocity error makes over the step
      e += (eq_[i] / sq) * (eq_[i] / sq) + evs * evs;
    }
    return std::sqrt(e / (2.0 * N_));
  }

  const Model& m_;
  Dynamics dyn_;
  PivotedBandMatrix S_;  // 3N x 3N stage matrix, interleaved [kg ...]
  BandMatrix E_;         // N x N error-estimate matrix s^2 M + s D + K [N/m ...]
  Eigen::VectorXd b_;    // 3N: stage right-hand sides, then stage accelerations A (interleaved) [m/s^2 ...]
  Eigen::VectorXd q0_, v0_, a0_;  // N: state and acceleration at t_ [m, m/s, m/s^2 ...]
  Eigen::VectorXd r0_;            // N: f - D v - K q at t_ (= M a) [N ...]
  Eigen::VectorXd q1_, v1_, a1_;  // N: step end candidate
  Eigen::VectorXd qa_, va_, aa_;  // N: start of the last accepted step (dense output)
  Eigen::VectorXd eq_, ev_;       // N: error estimate, q and v parts [m, m/s ...]
  Eigen::VectorXd zq_, mzv_;      // N: sum_i dd_i Z_i / h, q part and M times the v part
  Eigen::VectorXd tmp_, tmp2_;    // N scratch
  double aa_c_[3][3];             // a^2, the Radau matrix squared
  int N_ = 0;
  long naccpt_ = 0;
  bool first_ = true, rejected_last_ = false;
  double t_ = 0, t_end_ = 0, t0_ = 0, h_ = 0, h_last_ = 0;
  double hacc_ = 0, erracc_ = 1e-2;  // last accepted step and its error (Gustafsson)
};

}  // namespace

std::unique_ptr<Integrator> make_radau5(const Model& m) { return std::make_unique<Radau5>(m); }

}  // namespace slidelink
