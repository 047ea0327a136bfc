#include "core/drive.hpp"

#include <algorithm>

namespace slidelink {

double ForceLaw::at(double t, double q, double qd) const {
  switch (kind) {
    case Kind::constant: return value;
    case Kind::table: {
      if (t <= table.front().t) return table.front().F;
      if (t >= table.back().t) return table.back().F;
      const auto hi = std::upper_bound(table.begin(), table.end(), t, [](double x, const Row& r) { return x < r.t; });
      const Row& a = *(hi - 1);
      const Row& b = *hi;
      return a.F + (b.F - a.F) * ((t - a.t) / (b.t - a.t));
    }
    case Kind::pd: {
      const JointValue r = evaluate(reference, t);
      return kp * (r.q - q) + kd * (r.qd - qd);
    }
  }
  return 0.0;
}

void force_breaks(const ForceLaw& f, double T, std::vector<double>& out) {
  switch (f.kind) {
    case ForceLaw::Kind::constant: return;
    case ForceLaw::Kind::table:
      for (const ForceLaw::Row& r : f.table)
        if (inside_run(r.t, T)) out.push_back(r.t);
      return;
    case ForceLaw::Kind::pd: profile_breaks(f.reference, T, out); return;
  }
}

}  // namespace slidelink
