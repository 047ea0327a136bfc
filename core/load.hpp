#pragma once
// Case files: JSON -> validated Model. Every key is checked; errors name the
// dotted JSON path of the offending key.

#include <nlohmann/json_fwd.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/model.hpp"

namespace slidelink {

class LoadError : public std::runtime_error {
 public:
  LoadError(std::string path, const std::string& what)
      : std::runtime_error((path.empty() ? std::string("case") : path) + ": " + what),
        path_(std::move(path)) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Applies "dotted.key=value" overrides (value parsed as JSON, else a string).
void apply_overrides(nlohmann::json& j, const std::vector<std::string>& sets);

Model model_from_json(const nlohmann::json& j, const std::string& default_name = "case");

// Reads, overrides, validates and compiles. Throws LoadError.
Model load_case(const std::string& path, const std::vector<std::string>& sets = {});

// The model loaded again from m's case with more overrides ("solver.rtol=1e-8"):
// every default is resolved anew (release length for a new n). Throws LoadError.
Model vary(const Model& m, const std::vector<std::string>& sets);

// "key=value" with value printed to round-trip (%.17g).
std::string setting(const std::string& key, double value);

}  // namespace slidelink
