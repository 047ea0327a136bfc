// Radau IIA with S stages, order 2S - 1, L-stable (Hairer & Wanner,
// RADAU5 / RADAU): radau5 (S = 3) and radau9 (S = 5, the default), for
// M a + D v + K q = f. L-stability is the point: the transition element's
// stiff mode (EI/eps^3) no longer bounds the step as it does dopri5's. The
// order is what wins at tight tolerances, where the step is bounded by
// accuracy on the mesh's top modes (work_precision, paper cases: radau9
// takes 1.4-13x fewer steps than radau5 for the same error from 1e-6 to
// 1e-9 of peak, at 1.4-2.5x the cost per step).
//
// Unknowns: the stage accelerations A_s (s = 1..S) of the active DOFs. With
// y = (q, v) and the Radau matrix a,
//   Q_s = q0 + c_s h v0 + h^2 (a^2)_sj A_j,   V_s = v0 + h a_sj A_j,
//   M_s A_s + D_s V_s + K_s Q_s = f_s          (at t0 + c_s h),
// the same as Radau IIA on the first-order form. The method is stiffly
// accurate (c_S = 1): the step end is stage S.
//
// Stage solve (RADAU5's): simplified Newton on the matrices frozen at the
// step end, where a = V diag(lambda) V^-1 decouples the S N x N system into
// one real band system mu^2 M + mu D + K (mu = 1 / (h lambda)) and one
// complex one per conjugate pair, all of half-bandwidth 3. The equations are
// linear, so a time-invariant segment converges in one sweep; the sweeps
// that follow only correct for M, D, K, f changing over the step. The
// first node's change, by far the largest, is taken in exactly instead
// (setup_correction). A sweep that still contracts too slowly falls back
// to the coupled system solved directly (interleaved (DOF i, stage s) ->
// S i + s, half-width S (3 + 1) - 1, pivoted band LU): exact, and per
// step 1.3-1.7x the cost for radau5, 2.1-2.5x for radau9 (bench_cases fig07).
//
// Step size: RADAU5's embedded estimate of order S (with the
// refinement for stiff components after a rejection), measured on the
// displacements (norm() says why), and Gustafsson's predictive controller.
// Dense output: see interpolate().
#include <cmath>
#include <complex>
#include <cstdio>

#include "core/integrator.hpp"
#include "core/radau_tableau.hpp"

namespace slidelink {

namespace {

using cplx = std::complex<double>;

template <int S>
class RadauIIA final : public Integrator {
  static constexpr int K = Tableau<S>::K;
  static constexpr int hw = S * (BandMatrix::p + 1) - 1;  // half-width of the coupled stage system
  static constexpr int nd = S + 5;                         // dense output: conditions = coefficients

 public:
  explicit RadauIIA(const Model& m)
      : m_(m), dyn_(m), S_(S * m.dofs, hw, hw), E_(m.dofs), b_(Eigen::VectorXd::Zero(S * m.dofs)),
        Aprev_(b_), rhs_(b_), rs_(b_), ac_(b_), qc_(b_), vc_(b_), wr_(Eigen::VectorXd::Zero(m.dofs)),
        q0_(Eigen::VectorXd::Zero(m.dofs)), v0_(q0_), a0_(q0_), r0_(q0_), q1_(q0_), v1_(q0_), a1_(q0_),
        qa_(q0_), va_(q0_), aa_(q0_), eq_(q0_), ev_(q0_), zq_(q0_), mzv_(q0_), tmp_(q0_), tmp2_(q0_) {
    for (int s = 0; s < S; ++s) Ms_[s].reserve(m.dofs), Ds_[s].reserve(m.dofs), Ks_[s].reserve(m.dofs);
    for (int k = 1; k < K; ++k) C_[k].reserve(m.dofs), wc_[k] = Eigen::VectorXcd::Zero(m.dofs);
    for (int k = 0; k < K; ++k)
      for (int s = 0; s < S; ++s)
        for (int j = 0; j < S; ++j) VVi_[k][s][j] = tb_.V[s][k] * tb_.Vi[k][j];
    for (int be = 0; be < 2; ++be) {
      ur_[be] = Eigen::VectorXd::Zero(m.dofs);
      for (int k = 1; k < K; ++k) uc_[k][be] = Eigen::VectorXcd::Zero(m.dofs);
    }
    // Dense-output basis: row r of B is the condition r on the monomials theta^k.
    Eigen::Matrix<double, nd, nd> B = Eigen::Matrix<double, nd, nd>::Zero();
    for (int k = 0; k < nd; ++k) {
      B(0, k) = k == 0;                                 // q(0)
      B(1, k) = k == 1;                                 // q'(0) = h v0
      B(2, k) = k == 2 ? 2.0 : 0.0;                     // q''(0) = h^2 a0
      B(3, k) = 1.0;                                    // q(1)
      B(4, k) = k;                                      // q'(1) = h v1
      for (int j = 0; j < S; ++j)                       // q''(c_j) = h^2 A_j
        B(5 + j, k) = k >= 2 ? k * (k - 1) * std::pow(tb_.c[j], k - 2) : 0.0;
    }
    const Eigen::Matrix<double, nd, nd> P = B.fullPivLu().inverse();
    for (int k = 0; k < nd; ++k)
      for (int r = 0; r < nd; ++r) dense_[k][r] = P(k, r);
  }

  StepOutcome begin_segment(const State& s, double t_end) override {
    t_ = s.t;
    t_end_ = t_end;
    if (!dyn_.begin_segment(s.mesh)) return {false, "singular mass matrix"};
    N_ = dyn_.size();
    naccpt_ = 0;
    first_ = true;
    have_prev_ = false;
    faccon_ = 1.0;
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
      pass_empty_segment(s, t_, t_end_, t0_, h_last_);
      return {};
    }
    const SolverDef& sv = m_.solver;
    for (;;) {
      double h = 0.0;
      if (std::string why = trial_step(sv, t_, t_end_, h_, h); !why.empty()) return {false, why};
      if (!solve_stages(h)) return {false, "singular stage matrix (radau)"};
      const double err = estimate_error(h);

      constexpr double safe = 0.9, facl = 5.0, facr = 1.0 / 8.0;
      constexpr double expo = 1.0 / (S + 1);  // the estimate is of order S
      double quot = std::max(facr, std::min(facl, std::pow(err, expo) / safe));
      double hnew = h / quot;
      if (err <= 1.0) {
        // Gustafsson: the error history predicts the next step better than err alone.
        if (naccpt_ > 0) {
          double facgus = (hacc_ / h) * std::pow(err * err / erracc_, expo) / safe;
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
        Aprev_.swap(b_);  // the next solve overwrites all of b_
        have_prev_ = true;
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

  // Dense output: the polynomial in theta = (t - t0) / h of degree S + 4
  // through q, v at both ends, a at the start and the stage accelerations
  // (a at the end among them): local error O(h^(S+3)), which keeps the
  // interpolant below the order-(2S-1) step error at tight tolerances where
  // a quintic Hermite (O(h^6)) would not.
  void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) override {
    q.setZero();
    qd.setZero();
    const int off = dyn_.offset();
    const double h = h_last_, th = h > 0.0 ? (t - t0_) / h : 1.0;
    double phi[nd], dphi[nd];  // basis values and d/dtheta
    for (int m = 0; m < nd; ++m) {
      double v = 0.0, d = 0.0;
      for (int k = nd - 1; k >= 0; --k) v = v * th + dense_[k][m];
      for (int k = nd - 1; k >= 1; --k) d = d * th + k * dense_[k][m];
      phi[m] = v, dphi[m] = d;
    }
    const double h2 = h * h;
    for (int i = 0; i < N_; ++i) {
      const double* A = &Aprev_[S * i];
      double x = phi[0] * qa_[i] + phi[1] * h * va_[i] + phi[2] * h2 * aa_[i] + phi[3] * q0_[i] + phi[4] * h * v0_[i];
      double dx = dphi[0] * qa_[i] + dphi[1] * h * va_[i] + dphi[2] * h2 * aa_[i] + dphi[3] * q0_[i] +
                  dphi[4] * h * v0_[i];
      for (int j = 0; j < S; ++j) x += phi[5 + j] * h2 * A[j], dx += dphi[5 + j] * h2 * A[j];
      q[off + i] = x;
      qd[off + i] = h > 0.0 ? dx / h : v0_[i];
    }
    dyn_.reconstruct(t, q, qd);
  }

 private:
  // profiles -> assemble (at the S stage times) -> solve: the stage
  // accelerations into b_ (interleaved), the step end into q1_, v1_, a1_.
  bool solve_stages(double h) {
    const int N = N_;
    for (int s = 0; s < S; ++s) {
      dyn_.assemble_at(t_ + tb_.c[s] * h, /*factor_mass=*/false);
      ++stats_.rhs_evals;
      const System& sys = dyn_.system();
      Ms_[s] = sys.M, Ks_[s] = sys.K;
      if (sys.has_D) Ds_[s] = sys.D;
      for (int i = 0; i < N; ++i) tmp_[i] = q0_[i] + tb_.c[s] * h * v0_[i];
      dyn_.residual(tmp_.data(), v0_.data(), rhs_.data() + s * N);  // f - D v0 - K (q0 + c h v0)
    }
    // The blocks on the step-end matrices; E_ (the real one) also serves the error estimate.
    const System& sys = dyn_.system();
    constexpr int p = BandMatrix::p;
    const double mu0 = tb_.u1 / h;
    cplx mu[K], mu2[K];
    for (int k = 1; k < K; ++k) mu[k] = 1.0 / (h * tb_.lam[k]), mu2[k] = cmul(mu[k], mu[k]), C_[k].reset(N);
    E_.reset(N);
    for (int i = 0; i < N; ++i)
      for (int j = std::max(0, i - p); j <= std::min(N - 1, i + p); ++j) {
        const double Mij = sys.M(i, j), Kij = sys.K(i, j), Dij = sys.has_D ? sys.D(i, j) : 0.0;
        E_(i, j) = mu0 * mu0 * Mij + mu0 * Dij + Kij;
        for (int k = 1; k < K; ++k) C_[k](i, j) = mu2[k] * Mij + mu[k] * Dij + Kij;
      }
    e_factored_ = E_.factor();
    bool ok = e_factored_ && m_.solver.stage_solve != StageSolve::coupled;
    for (int k = 1; k < K && ok; ++k) ok = C_[k].factor();
    const bool can_correct = ok && N >= 2 && m_.solver.stage_solve == StageSolve::transformed;
    // Below a 1% change the sweeps converge in about two without it (measured:
    // 2.0-2.1 on fig04 n = 4, fig07 n = 64, fig13 n = 16 and 256, rare
    // failures from 1e-3 on, which retry with it) and its cost (six unit
    // block solves, a 2S x 2S LU) would not pay: applied from 1e-6 up it
    // made fig04 at n = 4 1.35x slower; from 1e-2 up, neutral there.
    corr_ = can_correct && setup_correction(h, 1e-2);
    bool solved = ok && newton(h);
    if (!solved && can_correct && !corr_) solved = (corr_ = setup_correction(h, 0.0)) && newton(h);  // before going direct
    if (!solved) {
      ++stats_.direct_solves;
      if (!solve_direct(h)) return false;
    }
    for (int i = 0; i < N; ++i) {
      const double* A = &b_[S * i];
      double dq = 0.0, dv = 0.0;
      for (int j = 0; j < S; ++j) dq += tb_.a2[S - 1][j] * A[j], dv += tb_.a[S - 1][j] * A[j];
      q1_[i] = q0_[i] + h * v0_[i] + h * h * dq;
      v1_[i] = v0_[i] + h * dv;
      a1_[i] = A[S - 1];
    }
    return true;
  }

  // Simplified Newton on the transformed system (RADAU5's stopping rule):
  // false if it does not converge fast enough, leaving the step to the
  // direct solve.
  bool newton(double h) {
    const int N = N_;
    const SolverDef& sv = m_.solver;
    constexpr double uround = 1e-16;
    constexpr int nit = 7;
    const double fnewt = std::max(10.0 * uround / sv.rtol, std::min(0.03, std::sqrt(sv.rtol)));
    const bool has_D = dyn_.system().has_D;  // the same at every stage time of a segment
    initial_guess(h);
    // The last step's contraction predicts this one's only under the same
    // solve: with the correction switched on or off, start afresh.
    if (corr_ != corr_last_) faccon_ = 1.0, corr_last_ = corr_;
    faccon_ = std::pow(std::max(faccon_, uround), 0.8);
    double dynold = 0.0, theta = 0.0;
    const double mu0 = tb_.u1 / h;
    cplx mu2[K];  // mu_k^2: the complex blocks' solutions scaled back to accelerations
    for (int k = 1; k < K; ++k) mu2[k] = 1.0 / (h * h * tb_.lam[k] * tb_.lam[k]);
    for (int it = 0; it < nit; ++it) {
      ++stats_.newton_iters;
      // Stage residuals R_s = rhs_s - M_s A_s - h D_s a_sj A_j - h^2 K_s (a^2)_sj A_j.
      for (int s = 0; s < S; ++s)
        for (int i = 0; i < N; ++i) {
          const double* A = &b_[S * i];
          double dq = 0.0, dv = 0.0;
          for (int j = 0; j < S; ++j) dq += tb_.a2[s][j] * A[j], dv += tb_.a[s][j] * A[j];
          ac_[s * N + i] = A[s];  // stage-major copies for the products
          qc_[s * N + i] = h * h * dq;
          vc_[s * N + i] = h * dv;
        }
      for (int s = 0; s < S; ++s)
        subtract_products(Ms_[s], &ac_[s * N], Ks_[s], &qc_[s * N], has_D ? &Ds_[s] : nullptr, &vc_[s * N],
                          &rhs_[s * N], &rs_[s * N]);
      // dA = V blockdiag(lambda-blocks)^-1 V^-1 R.
      for (int i = 0; i < N; ++i) {
        double w = 0.0;
        for (int s = 0; s < S; ++s) w += tb_.Vi[0][s].real() * rs_[s * N + i];
        wr_[i] = w;
        for (int k = 1; k < K; ++k) {
          cplx wc = 0.0;
          for (int s = 0; s < S; ++s) wc += tb_.Vi[k][s] * rs_[s * N + i];
          wc_[k][i] = wc;
        }
      }
      cplx* wk[K - 1];
      for (int k = 1; k < K; ++k) wk[k - 1] = wc_[k].data();
      solve_together(E_, wr_.data(), &C_[1], wk, K - 1);
      if (corr_) correct(mu0, mu2);
      double dyno = 0.0;
      for (int i = 0; i < N; ++i) {
        const double sq = sv.atol + sv.rtol * std::abs(q0_[i]);
        const double xr = mu0 * mu0 * wr_[i];
        cplx xc[K];
        for (int k = 1; k < K; ++k) xc[k] = cmul(mu2[k], wc_[k][i]);
        for (int s = 0; s < S; ++s) {
          double d = tb_.V[s][0].real() * xr;
          for (int k = 1; k < K; ++k) d += 2.0 * real_of_product(tb_.V[s][k], xc[k]);
          b_[S * i + s] += d;
          const double e = h * h * d / sq;
          dyno += e * e;
        }
      }
      dyno = std::sqrt(dyno / (S * N));
      if (!std::isfinite(dyno)) return false;
      if (it > 0) {
        theta = dyno / dynold;
        if (theta >= 0.99) return false;
        faccon_ = theta / (1.0 - theta);
        if (faccon_ * dyno * std::pow(theta, nit - 1 - it) / fnewt >= 1.0) return false;
      }
      dynold = std::max(dyno, uround);
      if (faccon_ * dyno <= fnewt) return true;
    }
    return false;
  }

  // The first node's correction. Over a step the stage matrices differ from
  // the step-end ones that the transformed blocks are built on, by far the
  // most in the first integrated node: the transition element's stiffness
  // goes as 1/eps^3 and its free length eps moves with the beam (n = 256,
  // fig13: +26% over a step at eps = 0.9 l, x60 right after a release).
  // Left to the Newton sweeps that variation stalls them (581 of 823 steps
  // fell back to the direct solve), so it is taken into the solve exactly:
  // with U the 2S unknowns (stage s, DOF 0 or 1) and C the change of the
  // stage operator on them, (P + U C U^T) x = R is solved by Woodbury,
  //   x = P^-1 (R - U y),  (I + C W) y = C U^T P^-1 R,  W = U^T P^-1 U,
  // and P^-1 U needs only two unit solves per block. The rest of the
  // variation (axial force, spin) is smooth and left to the sweeps.
  // Returns false when that change is below `threshold` of the frozen operator there.
  bool setup_correction(double h, double threshold) {
    const System& sys = dyn_.system();
    const bool has_D = sys.has_D;
    double frozen = 0.0, change = 0.0;
    for (int s = 0; s < S; ++s) {
      double sa = 0.0, sa2 = 0.0;
      for (int j = 0; j < S; ++j) sa += std::abs(tb_.a[s][j]), sa2 += std::abs(tb_.a2[s][j]);
      for (int al = 0; al < 2; ++al)
        for (int be = 0; be < 2; ++be) {
          const double dM = Ms_[s](al, be) - sys.M(al, be), dK = Ks_[s](al, be) - sys.K(al, be);
          const double dD = has_D ? Ds_[s](al, be) - sys.D(al, be) : 0.0;
          frozen = std::max(frozen, std::abs(sys.M(al, be)) + h * sa * (has_D ? std::abs(sys.D(al, be)) : 0.0) +
                                        h * h * sa2 * std::abs(sys.K(al, be)));
          change = std::max(change, std::abs(dM) + h * sa * std::abs(dD) + h * h * sa2 * std::abs(dK));
          for (int j = 0; j < S; ++j)
            Cw_(2 * s + al, 2 * j + be) = (s == j ? dM : 0.0) + h * tb_.a[s][j] * dD + h * h * tb_.a2[s][j] * dK;
        }
    }
    if (!(change > threshold * frozen)) return false;
    const int N = N_;
    for (int be = 0; be < 2; ++be) {
      ur_[be].head(N).setZero();
      ur_[be][be] = 1.0;
      E_.solve(ur_[be].data());
      for (int k = 1; k < K; ++k) {
        uc_[k][be].head(N).setZero();
        uc_[k][be][be] = 1.0;
        C_[k].solve(uc_[k][be].data());
      }
    }
    // W: the unit solution for (j, be), back-transformed, at (s, al).
    const double mu0 = tb_.u1 / h;
    cplx mu2[K];
    for (int k = 1; k < K; ++k) mu2[k] = 1.0 / (h * h * tb_.lam[k] * tb_.lam[k]);
    double xr[2][2];
    cplx xc[K][2][2];  // the blocks' (al, be) entries of their inverses, scaled back to accelerations
    for (int al = 0; al < 2; ++al)
      for (int be = 0; be < 2; ++be) {
        xr[al][be] = mu0 * mu0 * ur_[be][al];
        for (int k = 1; k < K; ++k) xc[k][al][be] = 2.0 * mu2[k] * uc_[k][be][al];
      }
    MatW Wm;
    for (int s = 0; s < S; ++s)
      for (int j = 0; j < S; ++j)
        for (int al = 0; al < 2; ++al)
          for (int be = 0; be < 2; ++be) {
            double w = VVi_[0][s][j].real() * xr[al][be];
            for (int k = 1; k < K; ++k) w += (VVi_[k][s][j] * xc[k][al][be]).real();
            Wm(2 * s + al, 2 * j + be) = w;
          }
    Gw_.compute(MatW::Identity() + Cw_ * Wm);
    return true;
  }

  // Woodbury's correction on the block solutions wr_, wc_ (transformed
  // space): subtract the block solutions of V^-1 U y.
  // mu0 = u1 / h; mu2[k] = 1 / (h lambda_k)^2, as in newton().
  void correct(double mu0, const cplx* mu2) {
    Eigen::Matrix<double, 2 * S, 1> g;  // U^T P^-1 R: the back-transformed solution at (s, DOF 0, 1)
    for (int s = 0; s < S; ++s)
      for (int al = 0; al < 2; ++al) {
        double d = mu0 * mu0 * tb_.V[s][0].real() * wr_[al];
        for (int k = 1; k < K; ++k) d += 2.0 * (tb_.V[s][k] * mu2[k] * wc_[k][al]).real();
        g[2 * s + al] = d;
      }
    const Eigen::Matrix<double, 2 * S, 1> y = Gw_.solve(Cw_ * g);
    for (int be = 0; be < 2; ++be) {
      double yr = 0.0;
      cplx yc[K];
      for (int k = 1; k < K; ++k) yc[k] = 0.0;
      for (int j = 0; j < S; ++j) {
        yr += tb_.Vi[0][j].real() * y[2 * j + be];
        for (int k = 1; k < K; ++k) yc[k] += tb_.Vi[k][j] * y[2 * j + be];
      }
      const int N = N_;
      for (int i = 0; i < N; ++i) wr_[i] -= yr * ur_[be][i];
      for (int k = 1; k < K; ++k)
        for (int i = 0; i < N; ++i) wc_[k][i] -= yc[k] * uc_[k][be][i];
    }
  }

  // Stage accelerations extrapolated from the last step's collocation
  // polynomial of a (through a at its start and its stages); a0 at a segment start.
  void initial_guess(double h) {
    const int N = N_;
    if (!have_prev_) {
      for (int i = 0; i < N; ++i)
        for (int s = 0; s < S; ++s) b_[S * i + s] = a0_[i];
      return;
    }
    double x[S + 1], w[S][S + 1];
    x[0] = 0.0;
    for (int j = 0; j < S; ++j) x[j + 1] = tb_.c[j];
    for (int s = 0; s < S; ++s) {
      const double xs = 1.0 + tb_.c[s] * h / h_last_;
      for (int j = 0; j <= S; ++j) {
        double l = 1.0;
        for (int m = 0; m <= S; ++m)
          if (m != j) l *= (xs - x[m]) / (x[j] - x[m]);
        w[s][j] = l;
      }
    }
    for (int i = 0; i < N; ++i) {
      const double* Ap = &Aprev_[S * i];
      for (int s = 0; s < S; ++s) {
        double g = w[s][0] * aa_[i];
        for (int j = 0; j < S; ++j) g += w[s][j + 1] * Ap[j];
        b_[S * i + s] = g;
      }
    }
  }

  // The coupled S N x S N stage system, interleaved, solved exactly.
  bool solve_direct(double h) {
    const int N = N_;
    constexpr int p = BandMatrix::p;
    const bool has_D = dyn_.system().has_D;
    S_.reset(S * N);
    for (int s = 0; s < S; ++s) {
      for (int i = 0; i < N; ++i) b_[S * i + s] = rhs_[s * N + i];
      for (int i = 0; i < N; ++i)
        for (int k = std::max(0, i - p); k <= std::min(N - 1, i + p); ++k) {
          const double Mik = Ms_[s](i, k), Kik = Ks_[s](i, k), Dik = has_D ? Ds_[s](i, k) : 0.0;
          for (int j = 0; j < S; ++j)
            S_(S * i + s, S * k + j) = (s == j ? Mik : 0.0) + h * tb_.a[s][j] * Dik + h * h * tb_.a2[s][j] * Kik;
        }
    }
    if (!S_.factor()) return false;
    S_.solve(b_.data());
    return true;
  }

  // RADAU5's estimate: e = (u1/h Mbar - J)^-1 (F0 + Mbar sum_i dd_i Z_i / h)
  // with Mbar = diag(I, M), J = [[0, I], [-K, -D]] at the step end, reduced
  // to one N x N band solve: (s^2 M + s D + K) e_q = c_v + (s M + D) c_q,
  // e_v = s e_q - c_q, s = u1 / h. Scaled RMS norm over (q, v).
  double estimate_error(double h) {
    const int N = N_;
    const System& sys = dyn_.system();  // assembled at the step end (c_S = 1)
    const double sg = tb_.u1 / h;
    for (int i = 0; i < N; ++i) {
      const double* A = &b_[S * i];
      double zq = 0.0, zv = 0.0;
      for (int s = 0; s < S; ++s) {
        double dq = 0.0, dv = 0.0;
        for (int j = 0; j < S; ++j) dq += tb_.a2[s][j] * A[j], dv += tb_.a[s][j] * A[j];
        zq += tb_.dd[s] * (tb_.c[s] * h * v0_[i] + h * h * dq);
        zv += tb_.dd[s] * h * dv;
      }
      zq_[i] = zq / h;
      tmp_[i] = zv / h;
    }
    sys.M.multiply(tmp_.data(), mzv_.data());
    for (int i = 0; i < N; ++i) eq_[i] = v0_[i] + zq_[i], ev_[i] = r0_[i] + mzv_[i];  // c = F0 + Mbar z
    if (!e_factored_) return 1e10;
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

  static inline const Tableau<S> tb_{};
  const Model& m_;
  Dynamics dyn_;
  BandMatrix Ms_[S], Ds_[S], Ks_[S];  // N x N: M, D, K at each stage time [kg, kg/s, N/m ...]
  PivotedBandMatrix S_;  // S N x S N coupled stage matrix, interleaved (direct fallback) [kg ...]
  BandMatrix E_;         // N x N real block u1^2/h^2 M + u1/h D + K, also the error estimate's [N/m ...]
  ComplexBandMatrix C_[K];  // N x N complex blocks mu^2 M + mu D + K, k >= 1 [N/m ...]
  Eigen::VectorXd b_;     // S N: stage accelerations A, interleaved [m/s^2 ...]
  Eigen::VectorXd Aprev_; // S N: the last accepted step's A (initial guess) [m/s^2 ...]
  Eigen::VectorXd rhs_;   // S N, stage-major: f - D v0 - K (q0 + c h v0) at each stage [N ...]
  Eigen::VectorXd rs_;    // S N, stage-major: Newton residuals [N ...]
  Eigen::VectorXd ac_, qc_, vc_;  // S N, stage-major: A_s, h^2 (a^2 A)_s, h (a A)_s [m/s^2, m, m/s ...]
  Eigen::VectorXd wr_;    // N: transformed residual, real block [N ...]
  Eigen::VectorXcd wc_[K];  // N: transformed residuals, complex blocks [N ...]
  Eigen::VectorXd q0_, v0_, a0_;  // N: state and acceleration at t_ [m, m/s, m/s^2 ...]
  Eigen::VectorXd r0_;            // N: f - D v - K q at t_ (= M a) [N ...]
  Eigen::VectorXd q1_, v1_, a1_;  // N: step end candidate
  Eigen::VectorXd qa_, va_, aa_;  // N: start of the last accepted step (dense output)
  Eigen::VectorXd eq_, ev_;       // N: error estimate, q and v parts [m, m/s ...]
  Eigen::VectorXd zq_, mzv_;      // N: sum_i dd_i Z_i / h, q part and M times the v part
  Eigen::VectorXd tmp_, tmp2_;    // N scratch
  cplx VVi_[K][S][S];  // V[s][k] Vi[k][j]: block k's part of stage j's unit solution at stage s
  using MatW = Eigen::Matrix<double, 2 * S, 2 * S>;  // (stage s, first-node DOF al) -> 2 s + al
  MatW Cw_;                        // the stage operator's change at the first node over the step-end one [kg ...]
  Eigen::PartialPivLU<MatW> Gw_;   // I + C W, factored
  Eigen::VectorXd ur_[2];          // N: E_^-1 e_0, E_^-1 e_1 [1 / (N/m) ...]
  Eigen::VectorXcd uc_[K][2];      // N: C_k^-1 e_0, C_k^-1 e_1 (k >= 1)
  bool corr_ = false;              // this step's solve carries the first-node correction
  bool corr_last_ = false;         // the last Newton solve's corr_
  int N_ = 0;
  long naccpt_ = 0;
  bool first_ = true, rejected_last_ = false, have_prev_ = false, e_factored_ = false;
  double dense_[nd][nd];  // dense-output basis: coefficient of theta^k in the basis function of datum r
  double faccon_ = 1.0;  // Newton: theta / (1 - theta) of the last sweep
  double t_ = 0, t_end_ = 0, t0_ = 0, h_ = 0, h_last_ = 0;
  double hacc_ = 0, erracc_ = 1e-2;  // last accepted step and its error (Gustafsson)
};

}  // namespace

std::unique_ptr<Integrator> make_radau5(const Model& m) { return std::make_unique<RadauIIA<3>>(m); }
std::unique_ptr<Integrator> make_radau9(const Model& m) { return std::make_unique<RadauIIA<5>>(m); }

}  // namespace slidelink
