#include "core/profile.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace slidelink {

JointValue evaluate(const Profile& p, double t) {
  switch (p.kind) {
    case ProfileKind::hold:
      return {p.start, 0.0, 0.0};
    case ProfileKind::constant_rate:
      return {p.start + p.rate * t, p.rate, 0.0};
    case ProfileKind::cycloidal: {
      const double tau = (t - p.begin) / p.time;
      if (tau <= 0.0) return {p.start, 0.0, 0.0};
      if (tau >= 1.0) return {p.start + p.delta, 0.0, 0.0};
      constexpr double two_pi = 2.0 * std::numbers::pi;
      const double s = std::sin(two_pi * tau), c = std::cos(two_pi * tau);
      return {p.start + p.delta * (tau - s / two_pi),
              p.delta / p.time * (1.0 - c),
              p.delta / (p.time * p.time) * two_pi * s};
    }
  }
  return {p.start, 0.0, 0.0};
}

void profile_breaks(const Profile& p, double T, std::vector<double>& out) {
  if (p.kind != ProfileKind::cycloidal || p.delta == 0.0) return;
  for (double t : {p.begin, p.begin + p.time})
    if (inside_run(t, T)) out.push_back(t);
}

bool is_static(const Profile& p) {
  switch (p.kind) {
    case ProfileKind::hold: return true;
    case ProfileKind::constant_rate: return p.rate == 0.0;
    case ProfileKind::cycloidal: return p.delta == 0.0;
  }
  return true;
}

}  // namespace slidelink
