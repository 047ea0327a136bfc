// Generalized-alpha (Chung & Hulbert 1993) for M a + D v + K d = f, linear in
// the state: one banded solve per step, second order, with high-frequency
// dissipation set by rho_inf (1 = none, 0 = annihilate in one step).
#include <Eigen/LU>
#include <cmath>
#include <cstdio>

#include "core/integrator.hpp"

namespace slidelink {

namespace {

class GeneralizedAlpha final : public Integrator {
 public:
  explicit GeneralizedAlpha(const Model& m)
      : Integrator(m), S_(m.dofs), a_(Eigen::VectorXd::Zero(capacity(m))),
        q0_(a_), v0_(a_), a0_(a_), q1_(a_), v1_(a_), rhs_(a_), tmp_(a_), vs_(a_), g_(a_), d_(a_),
        Z_(Eigen::MatrixXd::Zero(m.dofs, 3)), C_(Eigen::MatrixXd::Zero(m.dofs, 3)) {
    const double r = m.solver.rho_inf;
    am_ = (2.0 * r - 1.0) / (r + 1.0);
    af_ = r / (r + 1.0);
    gamma_ = 0.5 - am_ + af_;
    beta_ = 0.25 * (1.0 - am_ + af_) * (1.0 - am_ + af_);
  }

  StepOutcome begin_segment(const State& s, double t_end) override {
    if (StepOutcome o = start_segment(s, t_end); !o.ok) return o;
    load(s, q1_.data(), v1_.data());  // the state the first step starts from
    // Equal steps that land exactly on the segment end.
    const double span = t_end - s.t;
    const double n = std::ceil(span / m_.solver.dt - 1e-9);
    // More steps than the run may take (dt = 1e-308 asks for 1e308): the step
    // limit, said before the count is cast to an integer (UB beyond long's range).
    if (!(n <= static_cast<double>(m_.solver.max_steps - stats_.steps))) {
      char why[160];
      std::snprintf(why, sizeof why, "step limit reached: solver.dt = %g s needs %.3g steps in this segment, more than "
                    "solver.max_steps (%ld) allows", m_.solver.dt, n, m_.solver.max_steps);
      return {false, why};
    }
    const long steps = std::max(1L, static_cast<long>(n));
    h_ = span / static_cast<double>(steps);
    jac_age_ = kJacobianAge;  // the mesh status, and with it the sizes, may have changed
    // Restart from the true acceleration of the new segment.
    if (N_ > 0) {
      dyn_.accelerations(t_, q1_.data(), v1_.data(), a_.data());
      ++stats_.rhs_evals;
    }
    return {};
  }

  StepOutcome step(State& s) override {
    if (stats_.steps >= m_.solver.max_steps) return {false, "step limit reached"};
    if (m_.coupled) return coupled_step(s);
    const int N = N_;
    const double h = cut_to_segment_end(t_, h_);
    q0_.head(N) = q1_.head(N), v0_.head(N) = v1_.head(N), a0_.head(N) = a_.head(N);

    if (N > 0) {
      // profiles -> assemble at t_{n+1-alpha_f}
      dyn_.assemble_at(t_ + (1.0 - af_) * h, /*factor_mass=*/false);
      ++stats_.rhs_evals;
      const System& sys = dyn_.system();
      // solve: [(1-am) M + (1-af) gamma h D + (1-af) beta h^2 K] a1 = rhs
      const double cM = 1.0 - am_, cD = (1.0 - af_) * gamma_ * h, cK = (1.0 - af_) * beta_ * h * h;
      S_.reset(N);
      for (int i = 0; i < N; ++i)
        for (int j = std::max(0, i - BandMatrix::p); j <= std::min(N - 1, i + BandMatrix::p); ++j)
          S_(i, j) = cM * sys.M(i, j) + cK * sys.K(i, j) + (sys.has_D ? cD * sys.D(i, j) : 0.0);
      // Predicted displacement and velocity at t_{n+1-af} without the a1 part.
      for (int i = 0; i < N; ++i) {
        tmp_[i] = q0_[i] + (1.0 - af_) * (h * v0_[i] + h * h * (0.5 - beta_) * a_[i]);  // d*
        vs_[i] = v0_[i] + (1.0 - af_) * h * (1.0 - gamma_) * a_[i];                     // v*
      }
      dyn_.residual(tmp_.data(), vs_.data(), rhs_.data());  // f - D v* - K d*
      sys.M.multiply(a_.data(), tmp_.data());
      for (int i = 0; i < N; ++i) rhs_[i] -= am_ * tmp_[i];
      if (!S_.factor()) return {false, "singular effective matrix (generalized-alpha)"};
      S_.solve(rhs_.data());
      // integrate: Newmark updates with the new acceleration
      for (int i = 0; i < N; ++i) {
        const double a1 = rhs_[i];
        q1_[i] = q0_[i] + (h * v0_[i] + h * h * ((0.5 - beta_) * a_[i] + beta_ * a1));
        v1_[i] = v0_[i] + h * ((1.0 - gamma_) * a_[i] + gamma_ * a1);
        a_[i] = a1;
      }
    }
    accept_step(step_end(h), h, q1_.data(), v1_.data(), s);
    return {};
  }

  void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) override {
    // Cubic Hermite on (q, v) for q and on (v, a) for v: third order, above the method's second.
    const double h = h_last_, th = h > 0.0 ? (t - t0_) / h : 1.0;
    const double h00 = (1 + 2 * th) * (1 - th) * (1 - th), h10 = th * (1 - th) * (1 - th);
    const double h01 = th * th * (3 - 2 * th), h11 = th * th * (th - 1);
    write_output(t, q, qd, [&](double* qo, double* vo) {
      for (int i = 0; i < N_; ++i) {
        qo[i] = h00 * q0_[i] + h10 * h * v0_[i] + h01 * q1_[i] + h11 * h * v1_[i];
        vo[i] = h00 * v0_[i] + h10 * h * a0_[i] + h01 * v1_[i] + h11 * h * a_[i];
      }
    });
    t_out_ = t;
  }

  bool interpolated_accelerations(Eigen::VectorXd& qdd, Eigen::Vector3d& pdd) override {
    const double h = h_last_, th = h > 0.0 ? (t_out_ - t0_) / h : 1.0;
    // d/dt of the velocity's cubic Hermite: the method's own accelerations
    // at both ends, never K q of the dense state (docs/joint-forces.md).
    const double d00 = 6 * th * th - 6 * th, d10 = 3 * th * th - 4 * th + 1, d01 = -d00, d11 = 3 * th * th - 2 * th;
    for (int i = 0; i < N_; ++i)
      oa_[i] = h > 0.0 ? (d00 * v0_[i] + d01 * v1_[i]) / h + d10 * a0_[i] + d11 * a_[i] : a_[i];
    unpack_accelerations(t_out_, oa_.data(), qdd, pdd);
    return true;
  }

 private:
  // With free joints the equations are nonlinear in the state (docs/
  // coupled-dynamics.md section 6): the method's accelerations a^am =
  // (1 - am) a1 + am a0 must satisfy the coupled equations at (t_f, q_f(a1),
  // v_f(a1)). Newton on their residual (Dynamics::coupled_residual: one
  // assembly and one rigid-row evaluation per sweep) with the iteration
  // matrix (1 - am) M_c + c_D D + c_K K (PD gains included), M_c = [M, -C;
  // -C^T, A] the coupled mass matrix of a coupled solve (renewed every
  // kJacobianAge steps or when Newton slows): the banded elastic block
  // bordered by the free joints, solved by its Schur complement. The terms it leaves out (the rigid rows'
  // dependence on q, v, the elastic rows' on p, p', the mass matrix's on q)
  // make it converge linearly; it stops once a sweep moves q by under 1e-3
  // of the tolerance (measured in docs/coupled-dynamics.md section 6).
  StepOutcome coupled_step(State& s) {
    const int N = N_;
    const double h = cut_to_segment_end(t_, h_);
    q0_.head(N) = q1_.head(N), v0_.head(N) = v1_.head(N), a0_.head(N) = a_.head(N);
    // The iteration matrix is kept while Newton converges fast with it (it
    // changes slowly); a new segment, a new step size or a slow step renews it.
    const bool fresh = jac_age_ >= kJacobianAge || h != jac_h_ || last_sweeps_ > 3;
    if (fresh) build_iteration_matrix(h);
    ++jac_age_;
    StepOutcome o = newton(h);
    if (!o.ok && !fresh) {  // a stale matrix: once more with a new one, from the same start
      a_.head(N) = a0_.head(N);
      build_iteration_matrix(h);
      o = newton(h);
    }
    if (!o.ok) return o;
    for (int i = 0; i < N; ++i) {
      q1_[i] = q0_[i] + (h * v0_[i] + h * h * ((0.5 - beta_) * a0_[i] + beta_ * a_[i]));
      v1_[i] = v0_[i] + h * ((1.0 - gamma_) * a0_[i] + gamma_ * a_[i]);
    }
    accept_step(step_end(h), h, q1_.data(), v1_.data(), s);
    return {};
  }

  double cM() const { return 1.0 - am_; }
  double cD(double h) const { return (1.0 - af_) * gamma_ * h; }
  double cK(double h) const { return (1.0 - af_) * beta_ * h * h; }

  // q_f, v_f (at t_{n+1-af}) into tmp_, vs_ and a^am into g_, from the iterate a_.
  void stage(double h) {
    for (int i = 0; i < N_; ++i) {
      tmp_[i] = q0_[i] + (1.0 - af_) * (h * v0_[i] + h * h * ((0.5 - beta_) * a0_[i] + beta_ * a_[i]));
      vs_[i] = v0_[i] + (1.0 - af_) * h * ((1.0 - gamma_) * a0_[i] + gamma_ * a_[i]);
      g_[i] = cM() * a_[i] + am_ * a0_[i];
    }
  }

  // The coupled solve at the predictor (a1 = a0, which is also the first
  // iterate: an explicit acceleration is far off on a stiff mesh) gives M_c;
  // then S_e factored, Z = S_e^-1 C and the Schur complement.
  void build_iteration_matrix(double h) {
    const int Ne = dyn_.elastic_size(), nF = N_ - Ne;
    stage(h);
    dyn_.accelerations(t_ + (1.0 - af_) * h, tmp_.data(), vs_.data(), rhs_.data());
    ++stats_.rhs_evals;
    const System& sys = dyn_.system();
    const Eigen::MatrixXd& C = dyn_.coupling_columns();
    C_.leftCols(nF).topRows(Ne) = C.leftCols(nF).topRows(Ne);
    A_ = dyn_.joint_mass();
    S_.reset(Ne);
    for (int i = 0; i < Ne; ++i)
      for (int j = std::max(0, i - BandMatrix::p); j <= std::min(Ne - 1, i + BandMatrix::p); ++j)
        S_(i, j) = cM() * sys.M(i, j) + cK(h) * sys.K(i, j) + (sys.has_D ? cD(h) * sys.D(i, j) : 0.0);
    factored_ = S_.factor();
    Eigen::Matrix3d schur = Eigen::Matrix3d::Identity();  // cM A - cM^2 C^T S_e^-1 C; unused rows identity
    for (int k = 0; k < nF && factored_; ++k) {
      for (int i = 0; i < Ne; ++i) Z_(i, k) = C_(i, k);
      S_.solve(Z_.col(k).data());
    }
    for (int r = 0; r < nF; ++r)
      for (int k = 0; k < nF; ++k)
        schur(r, k) = cM() * A_(r, k) - cM() * cM() * C_.col(r).head(Ne).dot(Z_.col(k).head(Ne));
    // A PD law's own stiffness and damping: against the rows' effective inertia
    // with the beam free to flex (the Schur complement) they are not small.
    for (int r = 0; r < nF; ++r) {
      const ForceLaw& law = m_.drives[m_.free_index[r]].force;
      if (law.kind == ForceLaw::Kind::pd) schur(r, r) += cK(h) * law.kp + cD(h) * law.kd;
    }
    lu_.compute(schur);
    jac_age_ = 0;
    jac_h_ = h;
  }

  // Newton from the iterate a_ to the step's accelerations.
  StepOutcome newton(double h) {
    if (!factored_) return {false, "singular effective matrix (generalized-alpha)"};
    const int N = N_, Ne = dyn_.elastic_size(), nF = N - Ne;
    const double tf = t_ + (1.0 - af_) * h, c = cM();
    const SolverDef& sv = m_.solver;
    // Sweeps on the cheap residual while they contract; where they do not
    // (a free segment just released, its stiffness EI/eps^3 coupling into the
    // rigid rows through the shortening), on the accelerations of a coupled
    // solve instead, R = M_c (a^am - F): slower, but the coupling is exact.
    bool exact = false;
    double last = INFINITY;
    for (int it = 0;; ++it) {
      if (it == 60) return {false, "Newton on the coupled equations did not converge (generalized-alpha)"};
      stage(h);
      if (!exact) {
        dyn_.coupled_residual(tf, tmp_.data(), vs_.data(), g_.data(), rhs_.data());
      } else {
        dyn_.accelerations(tf, tmp_.data(), vs_.data(), rhs_.data());
        const Eigen::MatrixXd& C = dyn_.coupling_columns();
        const Eigen::Matrix3d& A = dyn_.joint_mass();
        for (int i = 0; i < N; ++i) g_[i] -= rhs_[i];
        dyn_.system().M.multiply(g_.data(), rhs_.data());
        for (int k = 0; k < nF; ++k) {
          const double gj = g_[Ne + k];
          for (int i = 0; i < Ne; ++i) rhs_[i] -= C(i, k) * gj;
          double Rk = -C.col(k).head(Ne).dot(g_.head(Ne));
          for (int r = 0; r < nF; ++r) Rk += A(k, r) * g_[Ne + r];
          rhs_[Ne + k] = Rk;
        }
      }
      ++stats_.rhs_evals;
      ++stats_.newton_iters;
      // J d = R, J = [S_e, -cM C; -cM C^T, cM A]: d_j from the Schur complement, then d_e.
      Eigen::Vector3d Rj = Eigen::Vector3d::Zero();
      for (int k = 0; k < nF; ++k) Rj[k] = rhs_[Ne + k];
      S_.solve(rhs_.data());  // S_e^-1 R_e
      for (int k = 0; k < nF; ++k) Rj[k] += c * C_.col(k).head(Ne).dot(rhs_.head(Ne));
      const Eigen::Vector3d dj = lu_.solve(Rj);
      double moved = 0.0;  // the sweep's change of q_{n+1}, in units of the tolerance
      for (int i = 0; i < N; ++i) {
        double d = i < Ne ? rhs_[i] : dj[i - Ne];
        if (i < Ne)
          for (int k = 0; k < nF; ++k) d += c * Z_(i, k) * dj[k];
        d_[i] = d;
        const double mv = std::abs(beta_ * h * h * d) / (sv.atol + sv.rtol * std::abs(q0_[i] + h * v0_[i]));
        moved = mv > moved || std::isnan(mv) ? mv : moved;
      }
      if (!exact && (!std::isfinite(moved) || (it >= 1 && moved > 0.5 * last))) {
        exact = true;  // not contracting: keep the iterate and change residuals
        last = INFINITY;
        continue;
      }
      if (!std::isfinite(moved)) return {false, "NaN in the coupled Newton iteration (generalized-alpha)"};
      for (int i = 0; i < N; ++i) a_[i] -= d_[i];
      last_sweeps_ = it + 1;
      if (moved < 1e-3) return {};
      last = moved;
    }
  }

  BandMatrix S_;              // N x N effective matrix [kg ...]
  Eigen::VectorXd oa_ = Eigen::VectorXd::Zero(capacity(m_));  // N: dense accelerations [m/s^2 ...]
  double t_out_ = 0.0;        // the last interpolate()'s time [s]
  Eigen::VectorXd a_;         // N: algorithmic acceleration at the step end [m/s^2 ...]
  Eigen::VectorXd q0_, v0_, a0_;  // N: step start [m, m/s, m/s^2 ...]
  Eigen::VectorXd q1_, v1_;       // N: step end (the state at t_) [m, m/s ...]
  Eigen::VectorXd rhs_, tmp_, vs_;  // N scratch
  Eigen::VectorXd g_;               // N: the coupled step's a^am, then its residual [m/s^2 ...]
  Eigen::VectorXd d_;               // N: a Newton sweep's correction [m/s^2 ...]
  Eigen::MatrixXd Z_;               // N x 3: S_e^-1 C (coupled steps)
  double am_ = 0, af_ = 0, gamma_ = 0.5, beta_ = 0.25;  // the method's parameters from rho_inf
  double h_ = 0;              // the segment's step [s]
  static constexpr int kJacobianAge = 20;  // steps an iteration matrix serves at most
  Eigen::MatrixXd C_;            // N x 3: the coupled mass matrix's border C of the last renewal [kg ...]
  Eigen::Matrix3d A_ = Eigen::Matrix3d::Identity();  // its free-rows block [kg m^2 ...]
  Eigen::PartialPivLU<Eigen::Matrix3d> lu_;          // the Schur complement, factored
  bool factored_ = false;        // S_ factored at the last renewal
  int jac_age_ = kJacobianAge;   // steps since the renewal (kJacobianAge: renew at the next step)
  double jac_h_ = 0;             // the step it was built for [s]
  int last_sweeps_ = 0;          // Newton sweeps of the last step
};

}  // namespace

std::unique_ptr<Integrator> make_generalized_alpha(const Model& m) {
  return std::make_unique<GeneralizedAlpha>(m);
}

}  // namespace slidelink
