#pragma once
// Joint profiles: closed-form q(t), q'(t), q''(t) for one joint.

#include <vector>

namespace slidelink {

enum class ProfileKind { hold, constant_rate, cycloidal };

struct Profile {
  ProfileKind kind = ProfileKind::hold;
  double start = 0.0;  // q(0) [m or rad]
  double rate = 0.0;   // constant_rate: dq/dt [m/s or rad/s]
  double delta = 0.0;  // cycloidal: total change [m or rad]
  double time = 1.0;   // cycloidal: duration of the motion [s]
  double begin = 0.0;  // cycloidal: start time [s]
};

struct JointValue {
  double q = 0.0;    // value [m or rad]
  double qd = 0.0;   // first time derivative
  double qdd = 0.0;  // second time derivative
};

JointValue evaluate(const Profile& p, double t);

// t lies inside (0, T), not within round-off of either end: an event
// there would only make an empty segment.
inline bool inside_run(double t, double T) { return t > 1e-12 * T && t < T * (1.0 - 1e-12); }

// Times in (0, T) where the profile's derivatives jump (a cycloidal
// motion's start and end: q''' jumps there), appended to out. The equations
// are smooth between them, so the integrators end a segment at each one
// rather than step across a kink in the forcing.
void profile_breaks(const Profile& p, double T, std::vector<double>& out);

// True when the profile never moves (lets callers skip work).
bool is_static(const Profile& p);

}  // namespace slidelink
