// Generalized-alpha (Chung & Hulbert 1993) for M a + D v + K d = f, linear in
// the state: one banded solve per step, second order, with high-frequency
// dissipation set by rho_inf (1 = none, 0 = annihilate in one step).
#include <cmath>

#include "core/integrator.hpp"

namespace slidelink {

namespace {

class GeneralizedAlpha final : public Integrator {
 public:
  explicit GeneralizedAlpha(const Model& m)
      : Integrator(m), S_(m.dofs), a_(Eigen::VectorXd::Zero(m.dofs)),
        q0_(a_), v0_(a_), a0_(a_), q1_(a_), v1_(a_), rhs_(a_), tmp_(a_), vs_(a_) {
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
    const long steps = std::max(1L, static_cast<long>(std::ceil(span / m_.solver.dt - 1e-9)));
    h_ = span / static_cast<double>(steps);
    // Restart from the true acceleration of the new segment.
    if (N_ > 0) {
      dyn_.assemble_at(t_);
      ++stats_.rhs_evals;
      dyn_.residual(q1_.data(), v1_.data(), a_.data());
      dyn_.solve_mass(a_.data());
    }
    return {};
  }

  StepOutcome step(State& s) override {
    if (stats_.steps >= m_.solver.max_steps) return {false, "step limit reached"};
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
  }

 private:
  BandMatrix S_;              // N x N effective matrix [kg ...]
  Eigen::VectorXd a_;         // N: algorithmic acceleration at the step end [m/s^2 ...]
  Eigen::VectorXd q0_, v0_, a0_;  // N: step start [m, m/s, m/s^2 ...]
  Eigen::VectorXd q1_, v1_;       // N: step end (the state at t_) [m, m/s ...]
  Eigen::VectorXd rhs_, tmp_, vs_;  // N scratch
  double am_ = 0, af_ = 0, gamma_ = 0.5, beta_ = 0.25;  // the method's parameters from rho_inf
  double h_ = 0;              // the segment's step [s]
};

}  // namespace

std::unique_ptr<Integrator> make_generalized_alpha(const Model& m) {
  return std::make_unique<GeneralizedAlpha>(m);
}

}  // namespace slidelink
