#pragma once
// One run's result, its files under DIR/runs/<id>/, and the summary built from
// them (docs/sweep.md). The same code serves `sweep`, `sweep-run` (local
// workers, GNU parallel, Slurm array tasks) and `sweep-collect`, so every path
// writes the same files and the same summary.

#include <nlohmann/json.hpp>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "sweep/spec.hpp"

namespace slidelink::sweep {

// plot-sweep's colour of group i of n when there are more groups than the
// plot's 8 series colours: hues spread evenly, alternately darker, so no two
// groups share one (RGB).
std::array<unsigned char, 3> group_colour(std::size_t i, std::size_t n);
// The colour plot-sweep marks failed runs in (near black: no group's).
inline constexpr std::array<unsigned char, 3> kFailedColour{30, 30, 30};

// When every joint has stopped for good: the latest end of a prescribed motion
// (cycloidal: begin + time; hold, or constant_rate at rate 0: 0). A joint that
// never stops (constant_rate, a free joint under a constant or table force)
// gives +inf; a PD-tracked free joint its reference's end. [s]
double motion_end(const Model& m);

// Summary figures of one run, accumulated sample by sample (the CSV's rows).
struct Metrics {
  double t_stop = INFINITY;   // motion_end() [s]
  double peak_tip = 0.0;      // max |tip_deflection| [m]
  double rms_tip = 0.0;       // sqrt(1/T int_0^T u^2 dt), trapezoidal over the samples [m]
  double residual = NAN;      // (max u - min u) / 2 over the samples at t >= t_stop; NaN if t_stop >= t_end [m]
  double peak_moment = 0.0;   // max |EI u''| at the hub exit [N m]
  double peak_torque1 = 0.0, peak_torque2 = 0.0, peak_slide_force = 0.0;  // max |.| (NaN: not computed) [N m, N m, N]

  // Sample t (increasing), tip deflection u, exit bending moment, joint forces.
  void add(double t, double u, double moment, double torque1, double torque2, double slide_force);
  void finish();  // rms and residual from the sums

 private:
  double t0_ = NAN, t_prev_ = 0.0, u2_prev_ = 0.0, int_u2_ = 0.0;
  double res_min_ = INFINITY, res_max_ = -INFINITY;
  bool any_ = false;
};

struct Estimate {  // core/convergence.hpp ErrorEstimate, the numbers a summary shows [m]
  double time_max = NAN, time_rms = NAN, space_max = NAN, space_rms = NAN, space_order = NAN;
  std::string failure;  // empty when it succeeded
};

// DIR/runs/<id>/result.json: written last, so its presence (with a matching
// hash and a trace of the recorded size) marks the run complete.
struct Result {
  std::string id;
  std::string status;     // "ok", "failed" (numerical failure, exit 3) or "crashed" (the worker died)
  int exit_code = 0;      // of `slidelink run` for the same case: 0, 3
  std::string cause;      // the failure's time and cause; warnings on an ok run
  double t_end = 0.0;     // time reached [s]
  Metrics metrics;        // ok runs
  long steps = 0, rejected = 0;
  std::optional<Estimate> estimate;  // when asked
  double cpu_s = 0.0;     // CPU time of the run in its worker: load, simulate, estimate, write [s]
  long trace_bytes = 0;   // size of trace.csv (ok runs)
  std::string host;       // where it ran
};

nlohmann::json to_json(const Result& r);
// A result file's content, or nothing if it is not one (format, fields).
std::optional<Result> result_from_json(const nlohmann::json& j);

// The sweep folder's layout.
std::string run_dir(const std::string& dir, const std::string& id);
std::string plan_path(const std::string& dir);     // DIR/sweep.json: the plan (axes, runs and their values)
std::string index_path(const std::string& dir);    // DIR/runs.txt: line i is run i's id (read by sweep-run)
std::string summary_path(const std::string& dir);  // DIR/summary.csv
std::string log_path(const std::string& dir);      // DIR/sweep.log: a line per run started and ended

// The run's result if its outputs are complete: result.json for this id, with
// an estimate if `need_estimate`, and trace.csv of the recorded size (ok runs).
std::optional<Result> complete_result(const std::string& dir, const std::string& id, bool need_estimate);

// Writes the plan's files (sweep.json, runs.txt, each run's case.json when
// missing). Atomic file by file. Throws std::runtime_error.
void write_plan(const std::string& dir, const Plan& plan);
// The plan as written by write_plan (axes, ids, values; no case JSON). Throws SpecError.
Plan read_plan(const std::string& dir);
// Run ids of DIR/runs.txt. Throws SpecError.
std::vector<std::string> read_index(const std::string& dir);

// summary.csv's header and rows, one per run of the plan in order; a run
// without a complete result has status "missing". Timing columns: cpu_s.
struct Summary {
  std::string csv;
  int ok = 0, failed = 0, missing = 0;
  std::vector<std::string> problems;  // one line per failed or missing run
};
Summary build_summary(const std::string& dir, const Plan& plan);

// Appends one line to DIR/sweep.log (O_APPEND: whole lines from concurrent workers).
void log_event(const std::string& dir, const std::string& line);

// A whole file as bytes; empty when it cannot be read.
std::string read_text(const std::string& path);

}  // namespace slidelink::sweep
