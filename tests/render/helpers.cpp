#include "helpers.hpp"

#include <unistd.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/kinematics.hpp"
#include "core/load.hpp"
#include "core/mesh.hpp"

namespace slidelink::render::test {

Model fig04_model(double duration, const std::string& extra_json) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "name": "fig04_test", "description": "test case",
    "beam": {"length": 3.6, "mass_per_length": 4.015, "EI": 756.65, "elements": 4},
    "hub": {"length": 0.2}, "arm": {"shoulder_length": 1.0},
    "joints": {"slide": {"profile": "constant_rate", "start": 1.8, "rate": 0.3}},
    "initial": {"tip_deflection": -0.005}, "formulation": "paper", "duration": 4.0})");
  j["duration"] = duration;
  if (!extra_json.empty()) j.merge_patch(nlohmann::json::parse(extra_json));
  return model_from_json(j);
}

RunRecord synthetic_record(const Model& m, const std::vector<double>& times,
                           const std::function<Eigen::VectorXd(double)>& q_of_t) {
  RunRecord r{m, times.size() > 1 ? times[1] - times[0] : 1.0, {}, true, {}};
  for (double t : times) {
    const Kinematics k = arm_kinematics(m, t);
    r.frames.push_back(FrameState{t, k, mesh_status(m, k.L.q), q_of_t(t), JointForces{NAN, NAN, NAN}});
  }
  return r;
}

int nearest_colour2(const Image& img, double x, double y, Rgba c, int r) {
  int best = 1 << 30;
  const int cx = static_cast<int>(x), cy = static_cast<int>(y);
  for (int yy = std::max(0, cy - r); yy <= std::min(img.height - 1, cy + r); ++yy)
    for (int xx = std::max(0, cx - r); xx <= std::min(img.width - 1, cx + r); ++xx)
      best = std::min(best, colour_distance2(img.at(xx, yy), c));
  return best;
}

TempDir::TempDir(const std::string& tag) {
  path = std::filesystem::temp_directory_path() / ("slidelink_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
}
TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path, ec);
}
std::size_t TempDir::entries() const {
  return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(path), {}));
}

}  // namespace slidelink::render::test
