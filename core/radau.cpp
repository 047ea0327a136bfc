// Radau IIA with S stages, order 2S - 1, L-stable (Hairer & Wanner,
// RADAU5 / RADAU): radau5 (S = 3) and radau9 (S = 5, the default), for
// M a + D v + K q = f. L-stability is the point: the transition element's
// stiff mode (EI/eps^3) no longer bounds the step as it does dopri5's. The
// order is what wins at tight tolerances, where the step is bounded by
// accuracy on the mesh's top modes (radau9 against radau5:
// docs/integrators.md).
//
// The method is Radau IIA on the first-order form, written in the stage
// accelerations; it is stiffly accurate (c_S = 1): the step end is stage S.
// By topic:
//   core/radau_tableau.hpp  the tableau, its eigen-decomposition, the stage
//                           sums and the transforms into and out of its blocks
//   core/radau_stages.hpp   the stage equations and their (transformed) solve
//   core/radau_control.hpp  the error estimate and the step-size controller
//   core/radau_dense.hpp    dense output
//   core/radau_coupled.hpp  the nonlinear stage equations of free joints,
//   core/radau_border.hpp   and their bordered blocks
// and here the step that ties them together.
#include <string>

#include "core/integrator.hpp"
#include "core/radau_control.hpp"
#include "core/radau_coupled.hpp"
#include "core/radau_dense.hpp"
#include "core/radau_stages.hpp"
#include "core/radau_tableau.hpp"

namespace slidelink {

namespace {

using radau::BlockShifts;

template <int S>
class RadauIIA final : public Integrator {
 public:
  explicit RadauIIA(const Model& m)
      : Integrator(m), stages_(m, tb_), control_(m.solver, capacity(m)), dense_(tb_, capacity(m)),
        q0_(Eigen::VectorXd::Zero(capacity(m))), v0_(q0_), a0_(q0_), r0_(q0_), q1_(q0_), v1_(q0_), a1_(q0_) {}

  StepOutcome begin_segment(const State& s, double t_end) override {
    if (StepOutcome o = start_segment(s, t_end); !o.ok) return o;
    stages_.begin_segment();
    control_.begin_segment();
    load(s, q0_.data(), v0_.data());
    if (N_ > 0 && m_.coupled) {
      dyn_.accelerations(t_, q0_.data(), v0_.data(), a0_.data());
      ++stats_.rhs_evals;
      if (h_ <= 0.0) h_ = m_.solver.dt > 0.0 ? m_.solver.dt : 1e-3;
    } else if (N_ > 0) {
      // The true acceleration of the new segment, and F0 for the error estimate.
      dyn_.assemble_at(t_);
      ++stats_.rhs_evals;
      dyn_.residual(q0_.data(), v0_.data(), r0_.data());
      a0_.head(N_) = r0_.head(N_);
      dyn_.solve_mass(a0_.data());
      if (h_ <= 0.0) h_ = m_.solver.dt > 0.0 ? m_.solver.dt : 1e-3;
    }
    return {};
  }

  // With free joints (core/radau_coupled.hpp) a step whose Newton sweeps
  // do not converge is retried at half size (RADAU5's rule), and the
  // estimate runs on the bordered operators with F0 = M_c a0.
  StepOutcome step(State& s) override {
    if (N_ == 0) {
      pass_empty_segment(s);
      return {};
    }
    const bool coupled = m_.coupled;
    for (;;) {
      double h = 0.0;
      if (std::string why = trial_step(h_, h); !why.empty()) {
        if (newton_failed_) why += " after the coupled Newton iteration failed to converge";
        return {false, why};
      }
      const BlockShifts<S> shifts(tb_, h);
      const radau::StepStart start{t_, h, q0_.data(), v0_.data(), a0_.data(), dense_.a_start(), h_last_};
      const radau::StepEnds ends{q0_.data(), v0_.data(), r0_.data(), q1_.data()};
      double err = 0.0;
      if (coupled) {
        if (!stages_.solve_coupled(dyn_, shifts, start, stats_)) {
          ++stats_.rejected;
          newton_failed_ = true;
          h_ = 0.5 * h;
          continue;
        }
        newton_failed_ = false;
        set_step_end(h);
        const radau::CoupledOps<S> ops{dyn_.system(), stages_.border(), stages_.real_block(), shifts.mu0};
        ops.mass(a0_.data(), r0_.data());
        err = control_.estimate(ops, stages_, tb_, h, shifts.mu0, ends, N_);
      } else {
        if (!stages_.solve(dyn_, shifts, start, stats_)) return {false, "singular stage matrix (radau)"};
        set_step_end(h);
        err = control_.estimate(dyn_, stages_, tb_, h, shifts.mu0, ends);
      }
      const double h_next = control_.next_step(h, err);
      if (err > 1.0) {
        ++stats_.rejected;
        h_ = h_next;
        continue;
      }
      dense_.keep_start(q0_.data(), v0_.data(), a0_.data(), N_);
      q0_.head(N_) = q1_.head(N_), v0_.head(N_) = v1_.head(N_), a0_.head(N_) = a1_.head(N_);
      stages_.accept();
      if (!coupled) dyn_.residual(q0_.data(), v0_.data(), r0_.data());  // F0 of the next step (last assembly: the step end)
      // A step cut short by the segment end may shrink the proposal, not grow it.
      if (h >= h_ || h_next < h_) h_ = h_next;
      accept_step(step_end(h), h, q0_.data(), v0_.data(), s);
      return {};
    }
  }

  void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) override {
    const double h = h_last_, th = h > 0.0 ? (t - t0_) / h : 1.0;
    write_output(t, q, qd, [&](double* qo, double* vo) {
      dense_.evaluate(th, h, q0_.data(), v0_.data(), stages_.last(), N_, qo, vo);
    });
    t_out_ = t;
  }

  bool interpolated_accelerations(Eigen::VectorXd& qdd, Eigen::Vector3d& pdd) override {
    const double h = h_last_, th = h > 0.0 ? (t_out_ - t0_) / h : 1.0;
    dense_.evaluate_acceleration(th, h, q0_.data(), v0_.data(), stages_.last(), N_, oa_.data());
    unpack_accelerations(t_out_, oa_.data(), qdd, pdd);
    return true;
  }

 private:
  // The step end from the solved stages: q1_, v1_, a1_ (stage S).
  void set_step_end(double h) {
    const double* acc = stages_.acc();
    for (int i = 0; i < N_; ++i) {
      const double* A = &acc[S * i];
      double dq, dv;
      tb_.stage_sums(S - 1, A, dq, dv);
      q1_[i] = q0_[i] + h * v0_[i] + h * h * dq;
      v1_[i] = v0_[i] + h * dv;
      a1_[i] = A[S - 1];
    }
  }

  // Built on first use, not at start-up: a run that never steps with Radau
  // does not pay for it.
  static const Tableau<S>& tableau() {
    static const Tableau<S> t;
    return t;
  }
  const Tableau<S>& tb_ = tableau();
  radau::StageSolver<S> stages_;
  radau::StepControl<S> control_;
  radau::DenseOutput<S> dense_;
  Eigen::VectorXd q0_, v0_, a0_;  // N: state and acceleration at t_ [m, m/s, m/s^2 ...]
  Eigen::VectorXd r0_;            // N: f - D v - K q at t_ (= M a) [N ...]
  Eigen::VectorXd q1_, v1_, a1_;  // N: the trial step's end [m, m/s, m/s^2 ...]
  Eigen::VectorXd oa_ = Eigen::VectorXd::Zero(capacity(m_));  // N: dense accelerations [m/s^2 ...]
  double t_out_ = 0.0;            // the last interpolate()'s time [s]
  double h_ = 0.0;                // the next step's proposal [s]
  bool newton_failed_ = false;    // the last coupled trial's sweeps did not converge
};

}  // namespace

std::unique_ptr<Integrator> make_radau5(const Model& m) { return std::make_unique<RadauIIA<3>>(m); }
std::unique_ptr<Integrator> make_radau9(const Model& m) { return std::make_unique<RadauIIA<5>>(m); }

}  // namespace slidelink
