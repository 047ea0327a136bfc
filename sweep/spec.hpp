#pragma once
// Sweep files (docs/sweep.md): a base case and axes of values, expanded into
// one validated case per run. Pure: no file is written here.

#include <nlohmann/json.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "core/load.hpp"

namespace slidelink::sweep {

// A bad sweep file or a generated case the loader refuses: what() names the
// key (dotted path into the sweep file, or the run and its axis values and the
// case key). Exit status 2.
using SpecError = LoadError;

struct Axis {
  std::string key;                     // dotted case key, as --set takes it
  std::vector<nlohmann::json> values;  // scalars, in run order
};

struct Run {
  int index = 0;                       // 0-based position in the plan
  std::vector<nlohmann::json> values;  // one per axis
  nlohmann::json case_json;            // the base case with the axis values set
  std::string id;                      // case_hash(case_json): the run's folder name
};

struct Plan {
  std::string name;         // the study: the base case's name
  std::string description;  // the sweep file's, or empty
  bool zip = false;         // axes combined element by element, else a full grid (last axis fastest)
  bool error_estimate = false;  // each run's error estimate too (~8x its cost)
  std::vector<Axis> axes;
  std::vector<Run> runs;
};

// Most runs one sweep may have (the plan is held in memory).
inline constexpr long kMaxRuns = 1'000'000;

// 16 hex digits of FNV-1a-64 over j.dump() (keys sorted, numbers round-trip):
// the same case gives the same id on every machine.
std::string case_hash(const nlohmann::json& j);

// The values of an axis given as a range: count points from `from` to `to`,
// evenly spaced (linear) or in ratio (log), rounded to 12 significant digits
// (0.1 .. 0.5 gives 0.3, not 0.30000000000000004); integral values as integers.
std::vector<nlohmann::json> range_values(double from, double to, int count, bool log);

// "key=value" text of an axis value for messages and legends (strings bare).
std::string value_text(const nlohmann::json& v);

// The plan of a sweep file already parsed. `base_dir` resolves a base given as
// a path; `default_name` names a base case without "name". `sets` as on the
// command line: combine, error_estimate, description and axes.I.FIELD change the
// sweep file (a JSON list is allowed for axes.I.values), base.KEY or any other
// KEY the base case. Every run's case is compiled (validated) before this
// returns. Throws SpecError.
Plan expand(nlohmann::json spec, const std::string& base_dir, const std::string& default_name,
            const std::vector<std::string>& sets = {});

// The same from a file. Throws SpecError.
Plan load_plan(const std::string& path, const std::vector<std::string>& sets = {});

}  // namespace slidelink::sweep
