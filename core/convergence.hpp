#pragma once
// Converged references and error estimates (issue 4): error metrics of a tip
// trace against a reference, observed orders of convergence, Richardson
// extrapolation, a mesh-refinement study, and the error estimate of one run.
//
// Conventions: a "trace" is the tip deflection at the output times
// t_k = k * interval (the same times for every n and every solver, so traces
// compare sample by sample). Errors are in metres; "max" is max_k |e_k|,
// "rms" is sqrt(mean_k e_k^2).

#include <functional>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/simulate.hpp"

namespace slidelink {

class Integrator;

// ---- pure functions --------------------------------------------------------

struct ErrorMetrics {
  double max_abs = 0.0;   // max_k |a_k - ref_k| [m]
  double rms = 0.0;       // sqrt(mean_k (a_k - ref_k)^2) [m]
  double peak_ref = 0.0;  // max_k |ref_k| [m]
};
// CPU time of this process (CLOCK_PROCESS_CPUTIME_ID). [ms]
double cpu_ms();

// Samples compared index by index; throws std::invalid_argument on a size
// mismatch or an empty trace.
ErrorMetrics error_metrics(const std::vector<double>& a, const std::vector<double>& ref);

// Order p from errors e_coarse at step h and e_fine at h / ratio:
// log(e_coarse / e_fine) / log(ratio). NaN unless both errors are > 0.
// The same formula gives the order from differences of successive solutions,
// d_k = ||u_k - u_{k+1}|| (no reference needed): observed_order(d_k, d_{k+1}, r).
double observed_order(double e_coarse, double e_fine, double ratio = 2.0);

// Least-squares slope of log e against log h (h decreasing or not): the order
// over a whole sequence. Points with e <= 0 are skipped; NaN with < 2 points.
double fitted_order(const std::vector<double>& h, const std::vector<double>& e);

// Richardson: u_c at h, u_f at h / ratio, order p, difference d = ||u_c - u_f||.
// Estimated error of the finer solution d / (r^p - 1), of the coarser
// d r^p / (r^p - 1). NaN for a non-finite or non-positive p.
double richardson_error_fine(double d, double p, double ratio = 2.0);
double richardson_error_coarse(double d, double p, double ratio = 2.0);
// Pointwise extrapolation u_f + (u_f - u_c) / (r^p - 1) (same sizes).
std::vector<double> richardson_extrapolate(const std::vector<double>& coarse,
                                           const std::vector<double>& fine, double p,
                                           double ratio = 2.0);

// ---- runs ------------------------------------------------------------------

struct TipTrace {
  std::vector<double> t;    // sample times [s]
  std::vector<double> tip;  // tip deflection [m]
  std::vector<double> joints[3];  // torque1 [N m], torque2 [N m], slide_force [N] (NaN: not computed)
  RunResult result;
  double cpu_ms = 0.0;      // CPU time of the run (CLOCK_PROCESS_CPUTIME_ID) [ms]
  double peak() const;      // max |tip| [m]
};
// Runs m (its own integrator, or `integ`) and records the tip at t = k * interval.
TipTrace tip_trace(const Model& m, double interval);
// The same, calling `at_sample(t)` at every sample (progress of a long run).
TipTrace tip_trace(const Model& m, double interval, const std::function<void(double t)>& at_sample);
TipTrace tip_trace(const Model& m, double interval, Integrator& integ);

// The model with n elements (reloaded: core/load.hpp vary()).
Model with_elements(const Model& m, int n);

// Progress of a study of several runs, for a progress line (app/progress.hpp):
// `runs_done` of `runs` (the current run counted by its simulated time), and
// `work` in [0, 1], the fraction of the study's expected cost done (runs
// weighted by their expected cost). Called at every output sample.
using StudyProgress = std::function<void(double runs_done, int runs, double work)>;

// Mesh-refinement study: traces at increasing n, errors against the finest.
struct MeshLevel {
  int elements = 0;
  TipTrace trace;
  ErrorMetrics vs_finest;          // error against the finest level [m]
  double diff_next_max = 0.0;      // ||u_n - u_{next n}||_max [m] (0 for the finest)
  double diff_next_rms = 0.0;      // same, rms [m]
  // Order from the differences of this level, the next and the one after
  // (observed_order(d_k, d_{k+1}, r)); NaN for the two finest levels.
  double order_max = 0.0, order_rms = 0.0;
  // Richardson estimate of this level's own error from (this, next) with the
  // order observed on (previous, this, next) -- or (this, next, after) for the
  // coarsest; NaN where no order is available. [m]
  double richardson_max = 0.0, richardson_rms = 0.0;
  // With an independent reference (mesh_study's `reference`): the true error
  // and the order it falls at from the previous level (NaN for the first).
  ErrorMetrics vs_reference;            // [m]
  double order_ref_max = 0.0, order_ref_rms = 0.0;
};
struct MeshStudy {
  std::vector<MeshLevel> levels;   // increasing n
  double peak = 0.0;               // max |tip| of the finest [m]
  // Richardson estimate of the finest level's remaining error, with the last
  // observed order (NaN with fewer than 3 levels). [m]
  double remaining_max = 0.0, remaining_rms = 0.0;
  double order_last = 0.0;         // order used for remaining_max
  bool ok = true;
  std::string failure;             // "n = N: cause" of the first failed run
};
// model_at(n) builds the model for n elements (solver settings included).
// Levels must be increasing; refinement ratios need not be 2 (each level uses
// its own n_{k+1} / n_k). `reference`, when given, is an independent solution
// at the same sample times (the spectral reference): each level's true error
// and order are measured against it, which a study of the mesh against
// itself cannot do (it may converge to a wrong answer).
// `progress` weights level n by its expected cost, n + 8.
MeshStudy mesh_study(const std::function<Model(int)>& model_at, const std::vector<int>& elements,
                     double interval, const TipTrace* reference = nullptr, const StudyProgress& progress = {});

// Error estimate of one run, for `slidelink run --error-estimate`.
//  time: the run repeated with the time error reduced --
//    generalized_alpha: at dt/2 and dt/4; the order is observed from the three
//      runs (clamped to [0.5, 6]) and the run's error is Richardson's
//      d(dt, dt/2) r^p / (r^p - 1).  Cost: ~6x the run.
//    adaptive methods (dopri5, cvode_*): at rtol/100 and atol/100, taken as the
//      reference: error = ||u - u_tight||. Cost: ~2.5x the run (dopri5).
//  space: the same solver settings at 2n and 4n (order observed from n, 2n,
//    4n; clamped to [0.5, 6]); error of the run = d(n, 2n) r^p / (r^p - 1).
//    Cost: ~2x + ~4x the run (generalized_alpha; more for explicit methods,
//    whose stable step shrinks with n).
// Total cost is printed by the caller from cpu_ms fields.
struct ErrorEstimate {
  bool ok = true;
  std::string failure;            // the failed extra run and its cause
  double peak = 0.0;              // max |tip| of the run [m]
  double time_max = 0.0, time_rms = 0.0;    // estimated time-integration error [m]
  double time_order = 0.0;        // observed (generalized_alpha) or NaN (reference run)
  std::string time_method;        // how time_* was obtained
  double space_max = 0.0, space_rms = 0.0;  // estimated discretisation error at n [m]
  double space_order = 0.0;       // observed from n, 2n, 4n
  // The joint forces' errors by the same runs, each relative to its column's
  // peak: torque1, torque2, slide_force (NaN where a run has no forces).
  struct Column {
    double peak = 0.0;                      // max |column| [N m or N]
    double time_max = 0.0, time_rms = 0.0;  // estimated time-integration error, of peak
    double space_max = 0.0, space_rms = 0.0;  // estimated discretisation error at n, of peak
  };
  Column joints[3];
  double run_cpu_ms = 0.0;        // the run itself [ms]
  double estimate_cpu_ms = 0.0;   // all extra runs [ms]
};
ErrorEstimate estimate_errors(const Model& m, const StudyProgress& progress = {});
// One-paragraph human-readable report of an estimate (stderr of `run`).
std::string describe(const ErrorEstimate& e);

}  // namespace slidelink
