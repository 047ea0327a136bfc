#pragma once
// Time integrators behind one small interface. A run is a sequence of
// segments with a fixed mesh status (their ends are the mesh events); an
// integrator steps inside a segment and interpolates its last step.

#include <memory>
#include <string>

#include "core/assemble.hpp"
#include "core/simulate.hpp"
#include "core/state.hpp"

namespace slidelink {

struct StepOutcome {
  bool ok = true;
  std::string cause;  // set only on failure
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Starts a segment ending at t_end from s (its mesh status already set).
  virtual StepOutcome begin_segment(const State& s, double t_end) = 0;
  // One accepted step, never past t_end.
  virtual StepOutcome step(State& s) = 0;
  // Dense output inside the last accepted step: full-size q, qd (2(n+1)).
  // Not const: a quasi-static node is reconstructed at t.
  virtual void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) = 0;
  const RunStats& stats() const { return stats_; }

 protected:
  RunStats stats_;
  // The next trial step of an adaptive method from t: the proposal h_prop cut
  // to land exactly on the segment end t_end. Empty cause, or the failure
  // (step-size collapse below solver.h_min, the solver.max_steps limit).
  std::string trial_step(const SolverDef& sv, double t, double t_end, double h_prop, double& h) const;
  // A segment with no integrated DOFs (the whole beam inside the hub): one
  // step to its end; t0 and h_last describe it for interpolate().
  void pass_empty_segment(State& s, double& t, double t_end, double& t0, double& h_last) {
    t0 = t;
    h_last = t_end - t;
    t = s.t = t_end;
    record_step(h_last);
  }
  void record_step(double h) {
    ++stats_.steps;
    stats_.h_min = stats_.steps == 1 ? h : std::min(stats_.h_min, h);
    stats_.h_max = std::max(stats_.h_max, h);
  }
};

// The integrator the model's solver.method names. Methods implemented outside
// core (library baselines) register a factory first; an unregistered method
// throws std::runtime_error.
std::unique_ptr<Integrator> make_integrator(const Model& m);
using IntegratorFactory = std::unique_ptr<Integrator> (*)(const Model&);
void register_integrator(Method method, IntegratorFactory factory);
bool has_integrator(Method method);

// Checks a state after a step: NaN/Inf and blow-up (|w| beyond L_t, far
// outside linear beam theory). Empty string when healthy.
std::string check_state(const Model& m, const State& s);

// The equations of one segment, shared by the integrators: the system the
// integrators see. With a quasi-static transition node (MeshStatus::
// quasi_static) its two DOFs are condensed out: the integrators step only the
// remaining ones (offset() / size()) and reconstruct() fills the node in.
class Dynamics {
 public:
  explicit Dynamics(const Model& m) : m_(m), full_(m), red_(m), Mf_(m.dofs) {}
  // Assembles and factors M for the segment's mesh status.
  bool begin_segment(const MeshStatus& s);
  // D, K, f at time t (profiles -> assemble -> condense).
  // With a time-varying mass (free segment) M is re-assembled and, unless
  // factor_mass is false, re-factored: implicit integrators only multiply by M.
  void assemble_at(double t, bool factor_mass = true);
  // r = f - D v - K q on the integrated DOFs (call after assemble_at).
  void residual(const double* q, const double* v, double* r) const;
  // a = M^{-1} r in place.
  void solve_mass(double* r) const { Mf_.solve(r); }
  // Fills the condensed node of full-size q, qd from the rest at time t
  // (assembles at t); no-op without condensation.
  void reconstruct(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd);

  const System& system() const { return cond_ ? red_ : full_; }
  // The condensed node's map q_o = y - X q_b at the last assembly (quasi-static segments).
  const Eigen::Matrix2d& condensed_X() const { return X_; }
  const Eigen::Vector2d& condensed_y() const { return y_; }
  const MeshStatus& mesh() const { return mesh_; }
  int size() const { return mesh_.active_dofs - cond_; }        // integrated DOFs
  int offset() const { return mesh_.dof_offset + cond_; }        // their first global index
  const Model& model() const { return m_; }

 private:
  void condense();

  const Model& m_;
  System full_;        // M, D, K, f on all active DOFs at the last assembly
  System red_;         // the same without the condensed node (quasi-static segments)
  BandMatrix Mf_;      // factored mass matrix of the integrated DOFs
  MeshStatus mesh_;
  Kinematics kin_;
  int cond_ = 0;       // condensed DOFs: 2 in a quasi-static segment, else 0
  bool mass_varies_ = false;  // free-segment transition element: M depends on eps(t)
  Eigen::Matrix2d X_ = Eigen::Matrix2d::Zero();  // q_o = y - X q_b (node o condensed, b the next node) [1, m]
  Eigen::Vector2d y_ = Eigen::Vector2d::Zero();  // [m, rad]
  mutable Eigen::VectorXd tmp_ = Eigen::VectorXd::Zero(m_.dofs);  // N scratch
};

}  // namespace slidelink
