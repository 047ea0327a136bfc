#pragma once
// How each joint moves: along a prescribed profile (core/profile.hpp), or
// free, under a prescribed generalised force (docs/coupled-dynamics.md
// section 6). A free joint's motion is a state of the run.

#include <array>
#include <vector>

#include "core/profile.hpp"

namespace slidelink {

// The generalised force on a free joint: torque [N m] on theta1/theta2,
// force [N] on the slide.
struct ForceLaw {
  enum class Kind { constant, table, pd };
  Kind kind = Kind::constant;
  double value = 0.0;  // constant
  struct Row {
    double t, F;       // [s], [N or N m]
  };
  std::vector<Row> table;  // rows by increasing t, linear between, held beyond the ends
  double kp = 0.0;         // pd: stiffness [N m/rad or N/m]
  double kd = 0.0;         // pd: damping [N m s/rad or N s/m]
  Profile reference;       // pd: the motion tracked

  // F at time t for the joint at q, qd.
  double at(double t, double q, double qd) const;
};

struct JointDrive {
  bool free = false;  // driven by `force` rather than following the case's profile
  ForceLaw force;
};

// Joint order everywhere: theta1, theta2, slide (L).
using JointDrives = std::array<JointDrive, 3>;

// Times in (0, T) where a free joint's force has a kink (table rows, a
// tracked cycloid's ends), appended to out: the integrators end segments there.
void force_breaks(const ForceLaw& f, double T, std::vector<double>& out);

}  // namespace slidelink
