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
  virtual void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) const = 0;
  const RunStats& stats() const { return stats_; }

 protected:
  RunStats stats_;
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

// Checks a state after a step: NaN/Inf and blow-up (|w| beyond 10 L_t, far
// outside linear beam theory). Empty string when healthy.
std::string check_state(const Model& m, const State& s);

// The equations of one segment, shared by the integrators.
class Dynamics {
 public:
  explicit Dynamics(const Model& m) : m_(m), sys_(m), Mf_(m.dofs) {}
  // Assembles and factors M for the segment's mesh status.
  bool begin_segment(const MeshStatus& s);
  // D, K, f at time t (profiles -> assemble).
  void assemble_at(double t) {
    kin_ = arm_kinematics(m_, t);
    update_free_length(m_, mesh_, kin_.L.q);
    assemble_dkf(m_, kin_, mesh_, sys_);
  }
  // r = f - D v - K q on the active DOFs (call after assemble_at).
  void residual(const double* q, const double* v, double* r) const;
  // a = M^{-1} r in place.
  void solve_mass(double* r) const { Mf_.solve(r); }
  const System& system() const { return sys_; }
  const MeshStatus& mesh() const { return mesh_; }
  int size() const { return mesh_.active_dofs; }
  const Model& model() const { return m_; }

 private:
  const Model& m_;
  System sys_;         // M, D, K, f at the last assembly
  BandMatrix Mf_;      // factored M of the segment
  MeshStatus mesh_;
  Kinematics kin_;
  mutable Eigen::VectorXd tmp_ = Eigen::VectorXd::Zero(m_.dofs);  // N scratch
};

}  // namespace slidelink
