#pragma once
// The "run record": one simulation, sampled at the frame times from the
// solver's dense output, copied out of core so frames can be drawn (and the
// bounding box, magnification and tip trace known) without re-running.

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "core/joint_forces.hpp"
#include "core/kinematics.hpp"
#include "core/mesh.hpp"
#include "core/model.hpp"
#include "core/simulate.hpp"

namespace slidelink::render {

struct FrameState {
  double t = 0.0;      // [s]
  Kinematics kin;      // rigid motion at t
  MeshStatus mesh;     // node status at t
  Eigen::VectorXd q;   // 2(n+1) nodal elastic coordinates: w [m], w' [rad]
  JointForces joints;  // what the joints exert at t (core/joint_forces.hpp) [N m, N m, N]
};

struct RunRecord {
  Model model;                     // the model the frames belong to
  double interval = 0.0;           // spacing of the frames [s]
  std::vector<FrameState> frames;  // t = k * interval, k = 0, 1, ...
  bool ok = true;                  // false: the solver failed (see failure)
  std::string failure;

  double tip_deflection(std::size_t k) const { return frames[k].q[model.dofs - 2]; }  // [m]
};

// Simulates once with sample_interval = `interval` (never forcing the step
// size); a failed run comes back with ok == false and the frames so far.
// `on_frame(frames recorded)` after each frame (a progress line); `also`,
// when given, sees every sample after its frame is stored (slidelink serve:
// the CSV rows and the progress of the same run).
RunRecord record_run(const Model& m, double interval, const std::function<void(std::size_t frames)>& on_frame = {},
                     const Observer& also = {});

}  // namespace slidelink::render
