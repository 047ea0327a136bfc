#include "core/spectral/simulate.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <complex>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/spectral/collocation.hpp"
#include "core/spectral/forces.hpp"
#include "core/spectral/galerkin.hpp"

namespace slidelink::spectral {

namespace {

// One Radau IIA step at a time on M a'' + D a' + K a = f (core/spectral/collocation.hpp).
//
// Stage equations, with X_i the stage accelerations (P each):
//   M_i X_i + D_i V_i + K_i Q_i = f_i,  V_i = v + h sum_j A_ij X_j,
//   Q_i = a + h c_i v + h^2 sum_j (A^2)_ij X_j.
// They are linear. They are solved by iterating with the matrices frozen at
// the step end, which A = T Lambda T^-1 splits into one real and (s-1)/2
// complex P x P blocks M + h lambda D + h^2 lambda^2 K (Hairer & Wanner IV.8);
// the matrices change little over a step, so two or three sweeps reach
// round-off. That costs ~3 P^3 per step instead of the (s P)^3 / 3 of the
// coupled system, which remains the fallback if the sweeps stall.
class Stepper {
 public:
  Stepper(const Model& m, const BasisIntegrals& B, const RadauTableau& tab)
      : m_(m), B_(B), tab_(tab), P_(B.P), s_(tab.s), sys_(static_cast<size_t>(tab.s), System(B.P)),
        X_(P_, s_), R_(P_, s_), Q_(P_, s_), V_(P_, s_), Rt_(P_, s_), Yt_(P_, s_), Bc_(P_, P_),
        e1_(P_), e2_(P_), y_(P_), a1_(P_), v1_(P_) {
    const Eigen::EigenSolver<Eigen::MatrixXd> es(tab.A);
    lambda_ = es.eigenvalues();
    T_ = es.eigenvectors();
    Tinv_ = T_.inverse();
    for (int k = 0; k < s_; ++k) {
      if (std::abs(lambda_[k].imag()) < 1e-12) real_ = k;
      else if (lambda_[k].imag() > 0) pos_.push_back(k);
    }
    // Pair each block with its conjugate (its solution is the conjugate).
    for (int k : pos_)
      for (int j = 0; j < s_; ++j)
        if (j != k && std::abs(lambda_[j] - std::conj(lambda_[k])) < 1e-10) conj_.push_back(j);
    lu_.resize(pos_.size(), Eigen::PartialPivLU<Eigen::MatrixXcd>(P_));
  }

  Eigen::VectorXd a, v, acc;  // P each: amplitudes [m], rates [m/s], accelerations [m/s^2] at t
  double t = 0.0;             // [s]
  long sweeps = 0, coupled = 0, factorizations = 0;  // transformed sweeps; coupled solves; block LUs

  void start(double t0) {
    t = t0;
    System& s0 = sys_[0];
    assemble(m_, B_, arm_kinematics(m_, t0), s0);
    acc = s0.M.partialPivLu().solve(s0.f - s0.D * v - s0.K * a);
  }

  // Attempts a step of h from t: the error estimate (<= 1 accepts), or NaN.
  double attempt(double h) {
    for (int i = 0; i < s_; ++i) assemble(m_, B_, arm_kinematics(m_, t + tab_.c[i] * h), sys_[i]);
    const System& se = sys_[s_ - 1];
    // The blocks are refactored only when h changes or the sweeps slow down:
    // the sweeps use the true stage matrices, so stale blocks cost sweeps, not accuracy.
    if (h != h_factored_ || last_sweeps_ > 3) factor_blocks(se, h), h_factored_ = h, ++factorizations;
    int n_sweeps = 0;
    const double scale = m_.solver.atol + m_.solver.rtol * std::sqrt(std::max(0.0, a.dot(B_.M0 * a)));
    X_.setZero();
    bool converged = false;
    for (int it = 0; it < 8 && !converged; ++it) {
      residual(h);
      if (!R_.allFinite()) return NAN;
      sweep();
      X_ += Yt_.leftCols(s_);
      ++sweeps, ++n_sweeps;
      // The correction's effect on the step-end displacement, against 1e-3 of the tolerance.
      y_.noalias() = Yt_.leftCols(s_) * tab_.A2.row(s_ - 1).transpose();
      converged = h * h * std::sqrt(std::max(0.0, y_.dot(B_.M0 * y_))) < 1e-3 * scale;
    }
    last_sweeps_ = n_sweeps;
    if (!converged) solve_coupled(h);
    for (int i = 0; i < s_; ++i) {
      V_.col(i) = v;
      V_.col(i).noalias() += h * (X_ * tab_.A.row(i).transpose());
      Q_.col(i) = a + (h * tab_.c[i]) * v;
      Q_.col(i).noalias() += (h * h) * (X_ * tab_.A2.row(i).transpose());
    }
    a1_ = Q_.col(s_ - 1);
    v1_ = V_.col(s_ - 1);
    if (!a1_.allFinite() || !v1_.allFinite()) return NAN;
    // Embedded estimate h (gamma0 F0 + sum e_i F_i), filtered by (I - h gamma0 J)^-1:
    // (M + h g D + h^2 g^2 K) y = M E2 - h g K E1, x = E1 + h g y; the real block is that matrix.
    const double g = tab_.gamma0;
    e1_ = (h * g) * v;
    e1_.noalias() += h * (V_ * tab_.e);
    e2_ = (h * g) * acc;
    e2_.noalias() += h * (X_ * tab_.e);
    y_.noalias() = se.M * e2_;
    y_.noalias() -= (h * g) * (se.K * e1_);
    e2_ = lu_real_.solve(y_);
    e1_.noalias() += (h * g) * e2_;
    const double err = std::sqrt(std::max(0.0, e1_.dot(B_.M0 * e1_)));
    const double size = std::sqrt(std::max({0.0, a.dot(B_.M0 * a), a1_.dot(B_.M0 * a1_)}));
    h_ = h;
    return err / (m_.solver.atol + m_.solver.rtol * size);
  }

  void accept() {
    t += h_;
    a = a1_;
    v = v1_;
    acc = X_.col(s_ - 1);
  }

 private:
  // LU of M + h lambda D + h^2 lambda^2 K for the real and each upper complex eigenvalue.
  void factor_blocks(const System& se, double h) {
    const double g = lambda_[real_].real();
    Br_ = se.M;
    Br_.noalias() += (h * g) * se.D;
    Br_.noalias() += (h * h * g * g) * se.K;
    lu_real_.compute(Br_);
    for (size_t p = 0; p < pos_.size(); ++p) {
      const std::complex<double> l = lambda_[pos_[p]];
      Bc_ = se.M.cast<std::complex<double>>();
      Bc_ += (h * l) * se.D.cast<std::complex<double>>();
      Bc_ += (h * h * l * l) * se.K.cast<std::complex<double>>();
      lu_[p].compute(Bc_);
    }
  }
  // R_i = f_i - M_i X_i - D_i V_i - K_i Q_i for the current X.
  void residual(double h) {
    for (int i = 0; i < s_; ++i) {
      const System& si = sys_[i];
      V_.col(i) = v;
      V_.col(i).noalias() += h * (X_ * tab_.A.row(i).transpose());
      Q_.col(i) = a + (h * tab_.c[i]) * v;
      Q_.col(i).noalias() += (h * h) * (X_ * tab_.A2.row(i).transpose());
      R_.col(i) = si.f;
      R_.col(i).noalias() -= si.M * X_.col(i);
      R_.col(i).noalias() -= si.D * V_.col(i);
      R_.col(i).noalias() -= si.K * Q_.col(i);
    }
  }
  // Yt_ (real part, first s columns) = frozen Newton matrix^-1 R_: transform, block solves, back.
  void sweep() {
    Rt_.noalias() = R_.cast<std::complex<double>>() * Tinv_.transpose();
    Rt_.col(real_) = lu_real_.solve(Rt_.col(real_).real()).cast<std::complex<double>>();
    for (size_t p = 0; p < pos_.size(); ++p) {
      Rt_.col(pos_[p]) = lu_[p].solve(Rt_.col(pos_[p]));
      Rt_.col(conj_[p]) = Rt_.col(pos_[p]).conjugate();
    }
    Yt_ = (Rt_ * T_.transpose()).real();
  }
  // The coupled s P x s P system, directly (fallback).
  void solve_coupled(double h) {
    ++coupled;
    Eigen::MatrixXd S(s_ * P_, s_ * P_);
    Eigen::VectorXd rhs(s_ * P_);
    for (int i = 0; i < s_; ++i) {
      const System& si = sys_[i];
      for (int j = 0; j < s_; ++j) {
        auto blk = S.block(i * P_, j * P_, P_, P_);
        blk.noalias() = (h * tab_.A(i, j)) * si.D;
        blk.noalias() += (h * h * tab_.A2(i, j)) * si.K;
        if (i == j) blk += si.M;
      }
      rhs.segment(i * P_, P_) = si.f - si.D * v - si.K * (a + (h * tab_.c[i]) * v);
    }
    const Eigen::VectorXd x = S.partialPivLu().solve(rhs);
    for (int i = 0; i < s_; ++i) X_.col(i) = x.segment(i * P_, P_);
  }

  const Model& m_;
  const BasisIntegrals& B_;
  const RadauTableau& tab_;
  int P_, s_;
  std::vector<System> sys_;                     // the s stage systems
  Eigen::VectorXcd lambda_;                     // s eigenvalues of A
  Eigen::MatrixXcd T_, Tinv_;                   // s x s eigenvectors of A and their inverse
  int real_ = 0;                                // index of the real eigenvalue
  std::vector<int> pos_, conj_;                 // upper complex eigenvalues and their conjugates
  Eigen::MatrixXd X_, R_, Q_, V_;               // P x s: stage accelerations [m/s^2], residuals [N], displacements [m], rates [m/s]
  Eigen::MatrixXcd Rt_;                         // P x s transformed residuals
  Eigen::MatrixXd Yt_;                          // P x s correction
  Eigen::MatrixXd Br_;                          // P x P real block (also the error filter)
  Eigen::MatrixXcd Bc_;                         // P x P complex block
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_real_;
  std::vector<Eigen::PartialPivLU<Eigen::MatrixXcd>> lu_;
  Eigen::VectorXd e1_, e2_, y_, a1_, v1_;       // P scratch
  double h_ = 0.0;                              // last attempted step [s]
  double h_factored_ = -1.0;                    // h of the current block LUs [s]
  int last_sweeps_ = 0;                         // sweeps of the last attempt
};

std::string at_time(const char* cause, double t) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s at t = %.9g s", cause, t);
  return buf;
}

enum class Attempt { accepted, rejected, failed };

// One attempted step toward t_stop with step control (h, rejected carry the
// controller's state); counts, checks and diagnoses into res.
Attempt attempt_step(const Model& m, const BasisIntegrals& B, const RadauTableau& tab, double t_stop, Stepper& st,
                     double& h, bool& rejected, RunResult& res, BucklingWatch& watch) {
  const double left = t_stop - st.t;
  // Land on the segment end: stretch a step that would leave a sliver.
  const bool last = h > 0.9 * left;
  const double hs = last ? left : h;
  if (hs < m.solver.h_min) {
    watch.report(at_time("step-size collapse (h below solver.h_min)", st.t), res);
    return Attempt::failed;
  }
  if (res.stats.steps + res.stats.rejected >= m.solver.max_steps) {
    watch.report(at_time("step limit solver.max_steps reached", st.t), res);
    return Attempt::failed;
  }
  const double err = st.attempt(hs);
  ++res.stats.rhs_evals;
  if (!std::isfinite(err)) {
    watch.report(at_time("non-finite state (NaN/Inf)", st.t), res);
    return Attempt::failed;
  }
  const double grow = 0.9 * std::pow(std::max(err, 1e-10), -1.0 / (tab.s + 1));
  if (err > 1.0) {
    ++res.stats.rejected;
    h = hs * std::max(0.1, grow);
    rejected = true;
    return Attempt::rejected;
  }
  st.accept();
  if (last) st.t = t_stop;  // exactly, so the next segment or sample starts there
  ++res.stats.steps;
  res.stats.h_min = res.stats.steps == 1 ? hs : std::min(res.stats.h_min, hs);
  res.stats.h_max = std::max(res.stats.h_max, hs);
  const double h_new = hs * std::min(rejected ? 1.0 : 4.0, std::max(0.2, grow));
  h = last ? std::max(h_new, h) : h_new;  // a step cut short to land keeps the proposal
  if (!last && h > hs && h < 1.2 * hs) h = hs;  // keeps the factored blocks (RADAU5's rule)
  rejected = false;
  watch.update(m, st.t);
  if (std::abs(tip_deflection(B, st.a)) > m.beam.length) {
    watch.report(at_time("blow-up (|w| beyond the beam length)", st.t), res);
    return Attempt::failed;
  }
  return Attempt::accepted;
}

}  // namespace

RunResult simulate(const Model& m, double interval, const Observer& observe) {
  RunResult res;
  const BasisIntegrals B = basis_integrals(m.beam.modes);
  const RadauTableau tab = radau_tableau(m.solver.stages);
  Stepper st(m, B, tab);
  initial_state(m, B, st.a, st.v);
  st.start(0.0);

  const double T = m.duration;
  const long n_samples = static_cast<long>(std::floor(T / interval + 1e-9)) + 1;
  long next = 0;
  // Inverse dynamics at the samples (core/spectral/forces.hpp): the samples
  // are step ends, where acc is the last stage's, consistent acceleration.
  JointForceEvaluator forces(m, B.P);
  double work = 0.0, p_last = 0.0, t_last = 0.0;  // joint work so far, the last sample's power and time
  auto emit = [&](double t, const Eigen::VectorXd& a, const Eigen::VectorXd& ad, const Eigen::VectorXd& add) {
    const Kinematics k = arm_kinematics(m, t);
    Sample smp{t, &k, nullptr, nullptr, nullptr};
    smp.tip_deflection = tip_deflection(B, a);
    smp.tip_slope = tip_slope(B, a, k.L.q);
    smp.elastic_energy = elastic_energy(m, B, a, ad, k.L.q, k.L.qd);
    smp.exit_curvature = exit_curvature(B, a, k.L.q);
    const ForceSample f = forces.at(t, a, ad, add);
    smp.joints = f.joints;
    smp.energy = f.energy;
    const double power = f.joints.torque1 * k.theta1.qd + f.joints.torque2 * k.theta2.qd + f.joints.slide_force * k.L.qd;
    if (t > 0.0) work += 0.5 * (power + p_last) * (t - t_last);  // trapezoidal, as the FE runs
    p_last = power, t_last = t;
    smp.joint_work = work;
    observe(smp);
  };
  if (observe) emit(0.0, st.a, st.v, st.acc);
  next = 1;
  BucklingWatch watch;  // a failure is diagnosed as physics or numerics, as for the FE runs
  watch.update(m, 0.0);

  // Segments end where a joint's motion starts or stops (the third derivative jumps there).
  std::vector<double> ends = m.profile_breaks;
  ends.push_back(T);
  double h = std::min(m.solver.dt, ends.front());
  bool rejected = false;
  for (double t_end : ends) {
    ++res.stats.segments;
    while (st.t < t_end) {
      // Steps land on the sample times too: the samples are then step ends
      // (order 2s - 1), not the collocation polynomial (order s + 1), for a
      // few more steps (docs/performance-notes.md).
      const double t_stop = next < n_samples ? std::min(t_end, next * interval) : t_end;
      const Attempt at = attempt_step(m, B, tab, t_stop, st, h, rejected, res, watch);
      if (at == Attempt::failed) break;
      if (at == Attempt::rejected) continue;
      while (next < n_samples) {
        const double ts = std::min(T, next * interval);
        if (ts > st.t * (1.0 + 1e-14) + 1e-14) break;
        if (observe) emit(ts, st.a, st.v, st.acc);  // steps land on the sample times
        ++next;
      }
    }
    if (!res.ok) break;
  }
  res.t_end = st.t;
  watch.summarise(res);
  res.stats.newton_iters = st.sweeps;
  res.stats.direct_solves = st.coupled;
  return res;
}

}  // namespace slidelink::spectral
