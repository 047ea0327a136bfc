#pragma once
// Running a model: initial state, the step loop, samples at output times.

#include <functional>
#include <string>
#include <vector>

#include <cmath>

#include "core/joint_forces.hpp"
#include "core/kinematics.hpp"
#include "core/assemble.hpp"
#include "core/state.hpp"

namespace slidelink {

// What an observer sees at a sample time (interpolated from the integrator's
// dense output; the step size is never forced to hit it).
struct Sample {
  double t = 0.0;                 // [s]
  const Kinematics* kin = nullptr;
  const MeshStatus* mesh = nullptr;
  const Eigen::VectorXd* q = nullptr;   // 2(n+1) [m, rad]
  const Eigen::VectorXd* qd = nullptr;  // 2(n+1) [m/s, rad/s]
  // What every discretisation answers (FE: from q, qd; spectral: q, qd, mesh are null).
  double tip_deflection = 0.0;  // [m]
  double tip_slope = 0.0;       // [rad]
  double elastic_energy = 0.0;  // 1/2 int rho (Du/Dt)^2 + 1/2 int EI u''^2 (+ end mass) [J]
  double exit_curvature = 0.0;  // u'' at the hub exit [1/m]
  // Inverse dynamics (FE: core/joint_forces.hpp; spectral: core/spectral/forces.hpp).
  JointForces joints{NAN, NAN, NAN};  // what the prescribed motion needs of the joints [N m, N m, N]
  double energy = NAN;        // kinetic + potential of the whole system [J]
  double joint_work = NAN;    // work of the three joint forces since t = 0, trapezoidal over the samples [J]
};

using Observer = std::function<void(const Sample&)>;

struct RunStats {
  long steps = 0;             // accepted steps
  long rejected = 0;          // rejected steps (adaptive methods)
  long rhs_evals = 0;         // right-hand side or matrix assemblies
  long newton_iters = 0;      // radau: simplified-Newton sweeps on the transformed stage system
  long direct_solves = 0;     // radau: steps whose stages fell back to the coupled direct solve
  double h_min = 0.0, h_max = 0.0;  // smallest/largest accepted step [s]
  int segments = 0;           // mesh-status segments (events + 1)
};

struct RunResult {
  bool ok = true;
  double t_end = 0.0;         // time reached [s]
  std::string failure;        // cause when !ok (NaN, step-size collapse, blow-up, ...)
  bool physical = false;      // the failure followed axial compression beyond buckling
  double buckling_ratio = 0;  // worst axial compression / buckling load over the run
  double buckling_t = 0;      // when it was worst [s]
  RunStats stats;
  // A force-driven slide's mesh events as located during the run, the first
  // kMaxEventTimes of them (capacity reserved before the step loop) [s].
  static constexpr std::size_t kMaxEventTimes = 64;
  std::vector<double> slide_events;
};

// The worst axial compression of a run so far, to tell a beam that buckles
// (physics) from an integrator that fails (numerics) when a run breaks down.
struct BucklingWatch {
  double ratio = 0.0, t = 0.0;  // worst compression / buckling load, and when [s]
  AxialLoad load;               // the axial load then
  void update(const Model& m, double time);  // kinematically driven
  void update(const Model& m, const Kinematics& k);
  // The cause prefixed by the diagnosis: "physical instability: ..." or "numerical failure (...)".
  std::string classify(const std::string& cause) const;
  void report(const std::string& cause, RunResult& res) const;  // res fails with classify(cause)
  void summarise(RunResult& res) const;                         // res.buckling_ratio, buckling_t
};

// Static tip-load shape scaled to the initial tip deflection, rates zero.
State initial_state(const Model& m);

class Integrator;

// Runs [0, duration], calling `observe` at t = k * sample_interval (t = 0 included).
// Numerical trouble stops the run: the result says when and why.
RunResult simulate(const Model& m, double sample_interval, const Observer& observe);
// The same with an integrator supplied by the caller (library baselines, tests).
RunResult simulate(const Model& m, double sample_interval, const Observer& observe,
                   Integrator& integ);

}  // namespace slidelink
