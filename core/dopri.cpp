// Dormand-Prince 5(4) with embedded error control, FSAL and the 4th-order
// continuous extension (Hairer, Norsett & Wanner, "dopri5"), on the first-
// order form y = [q; v], y' = [v; M^{-1}(f - D v - K q)].
#include <cmath>
#include <cstdio>
#include <initializer_list>

#include "core/integrator.hpp"

namespace slidelink {

namespace {

constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
                 a76 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                 d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                 d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;

class Dopri5 final : public Integrator {
 public:
  explicit Dopri5(const Model& m)
      : Integrator(m), k_(Eigen::MatrixXd::Zero(2 * capacity(m), 7)),
        rc_(Eigen::MatrixXd::Zero(2 * capacity(m), 5)), y0_(Eigen::VectorXd::Zero(2 * capacity(m))),
        y1_(y0_), ys_(y0_) {}

  StepOutcome begin_segment(const State& s, double t_end) override {
    if (StepOutcome o = start_segment(s, t_end); !o.ok) return o;
    load(s, y0_.data(), y0_.data() + N_);
    if (N_ > 0) {
      rhs(t_, y0_.data(), k_.col(0).data());  // FSAL restarts at an event
      if (h_ <= 0.0) h_ = initial_step();
    }
    return {};
  }

  StepOutcome step(State& s) override {
    const int n2 = 2 * N_;
    if (N_ == 0) {
      pass_empty_segment(s);
      return {};
    }
    const SolverDef& sv = m_.solver;
    for (;;) {
      double h = 0.0;
      if (std::string why = trial_step(h_, h); !why.empty()) return {false, why};
      auto K = [&](int j) { return k_.col(j).data(); };
      stage(h, {a21}, ys_);
      rhs(t_ + c2 * h, ys_.data(), K(1));
      stage(h, {a31, a32}, ys_);
      rhs(t_ + c3 * h, ys_.data(), K(2));
      stage(h, {a41, a42, a43}, ys_);
      rhs(t_ + c4 * h, ys_.data(), K(3));
      stage(h, {a51, a52, a53, a54}, ys_);
      rhs(t_ + c5 * h, ys_.data(), K(4));
      stage(h, {a61, a62, a63, a64, a65}, ys_);
      rhs(t_ + h, ys_.data(), K(5));
      stage(h, {a71, 0.0, a73, a74, a75, a76}, y1_);
      rhs(t_ + h, y1_.data(), K(6));

      double err = 0.0;
      for (int i = 0; i < n2; ++i) {
        const double ei = h * (e1 * k_(i, 0) + e3 * k_(i, 2) + e4 * k_(i, 3) + e5 * k_(i, 4) +
                               e6 * k_(i, 5) + e7 * k_(i, 6));
        const double sk = sv.atol + sv.rtol * std::max(std::abs(y0_[i]), std::abs(y1_[i]));
        err += (ei / sk) * (ei / sk);
      }
      err = std::sqrt(err / n2);
      if (!std::isfinite(err)) err = 1e10;

      const double fac11 = std::pow(std::max(err, 1e-16), 0.17);
      if (err <= 1.0) {
        double fac = fac11 / std::pow(facold_, 0.04);
        fac = std::max(0.1, std::min(5.0, fac / 0.9));
        facold_ = std::max(err, 1e-4);
        for (int i = 0; i < n2; ++i) {
          const double dy = y1_[i] - y0_[i], bsp = h * k_(i, 0) - dy;
          rc_(i, 0) = y0_[i];
          rc_(i, 1) = dy;
          rc_(i, 2) = bsp;
          rc_(i, 3) = dy - h * k_(i, 6) - bsp;
          rc_(i, 4) = h * (d1 * k_(i, 0) + d3 * k_(i, 2) + d4 * k_(i, 3) + d5 * k_(i, 4) +
                           d6 * k_(i, 5) + d7 * k_(i, 6));
        }
        y0_.head(n2) = y1_.head(n2);
        k_.col(0).head(n2) = k_.col(6).head(n2);
        // A step cut short by the segment end may shrink the proposal, not grow it.
        if (h >= h_ || h / fac < h_) h_ = h / fac;
        accept_step(step_end(h), h, y0_.data(), y0_.data() + N_, s);
        return {};
      }
      ++stats_.rejected;
      h_ = h / std::min(5.0, fac11 / 0.9);
    }
  }

  void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) override {
    const double th = h_last_ > 0.0 ? (t - t0_) / h_last_ : 1.0, th1 = 1.0 - th;
    write_output(t, q, qd, [&](double* qo, double* vo) {
      for (int i = 0; i < 2 * N_; ++i) {
        const double y = rc_(i, 0) + th * (rc_(i, 1) + th1 * (rc_(i, 2) + th * (rc_(i, 3) + th1 * rc_(i, 4))));
        (i < N_ ? qo[i] : vo[i - N_]) = y;
      }
    });
  }

 private:
  // ys = y0 + h sum_j a_j k_j
  void stage(double h, std::initializer_list<double> a, Eigen::VectorXd& ys) const {
    const int n2 = 2 * N_;
    for (int i = 0; i < n2; ++i) {
      double acc = 0.0;
      int j = 0;
      for (double aj : a) acc += aj * k_(i, j++);
      ys[i] = y0_[i] + h * acc;
    }
  }

  // out = [v; M^{-1}(f - D v - K q)] at time t (profiles -> assemble -> solve)
  void rhs(double t, const double* y, double* out) {
    dyn_.first_order_rhs(t, y, out);
    ++stats_.rhs_evals;
  }

  // Hairer's starting step: from the sizes of y, y' and an Euler estimate of y''.
  double initial_step() {
    const SolverDef& sv = m_.solver;
    const int n2 = 2 * N_;
    double dn0 = 0, dn1 = 0;
    for (int i = 0; i < n2; ++i) {
      const double sk = sv.atol + sv.rtol * std::abs(y0_[i]);
      dn0 += (y0_[i] / sk) * (y0_[i] / sk);
      dn1 += (k_(i, 0) / sk) * (k_(i, 0) / sk);
    }
    dn0 = std::sqrt(dn0 / n2), dn1 = std::sqrt(dn1 / n2);
    double h = (dn0 < 1e-10 || dn1 < 1e-10) ? 1e-6 : 0.01 * dn0 / dn1;
    h = std::min(h, sv.dt > 0 ? 10.0 * sv.dt : 0.1);
    for (int i = 0; i < n2; ++i) ys_[i] = y0_[i] + h * k_(i, 0);
    rhs(t_ + h, ys_.data(), k_.col(1).data());
    double dn2 = 0;
    for (int i = 0; i < n2; ++i) {
      const double sk = sv.atol + sv.rtol * std::abs(y0_[i]);
      const double d = (k_(i, 1) - k_(i, 0)) / sk;
      dn2 += d * d;
    }
    dn2 = std::sqrt(dn2 / n2) / h;
    const double der = std::max(dn1, dn2);
    const double h1 = der <= 1e-15 ? std::max(1e-6, h * 1e-3) : std::pow(0.01 / der, 0.2);
    return std::min(100.0 * h, h1);
  }

  Eigen::MatrixXd k_;   // 2N x 7 stage derivatives [m/s, rad/s, m/s^2, rad/s^2]
  Eigen::MatrixXd rc_;  // 2N x 5 dense-output coefficients of the last step
  Eigen::VectorXd y0_, y1_, ys_;  // 2N: [q; v] at t_, the trial step's end, a stage [m, rad, m/s, rad/s]
  double h_ = 0;          // the next step's proposal [s]
  double facold_ = 1e-4;  // the last accepted step's error (step-size controller)
};

}  // namespace

std::unique_ptr<Integrator> make_dopri5(const Model& m) { return std::make_unique<Dopri5>(m); }

}  // namespace slidelink
