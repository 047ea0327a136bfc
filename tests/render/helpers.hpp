#pragma once
// Shared by the render tests: small models, synthetic records, pixel queries.

#include <filesystem>
#include <functional>
#include <string>

#include "core/model.hpp"
#include "render/image.hpp"
#include "render/run_record.hpp"

namespace slidelink::render::test {

// The paper's beam (fig04): hub fixed, shoulder 1 m, deploying at 0.3 m/s.
Model fig04_model(double duration, const std::string& extra_json = "");

// A record whose states are given (t -> q), not simulated: pins the scene
// tests to exact shapes independent of the solver.
RunRecord synthetic_record(const Model& m, const std::vector<double>& times,
                           const std::function<Eigen::VectorXd(double)>& q_of_t);

// Smallest squared RGB distance to `c` in the (2r+1)^2 box around (x, y).
int nearest_colour2(const Image& img, double x, double y, Rgba c, int r = 1);

// A fresh, empty directory under $TMPDIR (removed by the destructor).
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag);
  ~TempDir();
  std::size_t entries() const;  // files in it
};

}  // namespace slidelink::render::test
