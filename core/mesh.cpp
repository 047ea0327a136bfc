#include "core/mesh.hpp"

#include <algorithm>
#include <cmath>

#include "core/profile.hpp"

namespace slidelink {

MeshStatus mesh_status(const Model& m, double L, double L_dot) {
  MeshStatus s;
  const int n = m.beam.elements;
  // Nodes are ordered tail to tip, so the free ones are a suffix.
  const double l = m.element_length;
  const SolverDef& sv = m.solver;
  int j = static_cast<int>(std::floor((m.beam.length - L + sv.release_length) / l));
  j = std::clamp(j, 0, n + 1);
  while (j > 0 && node_free(m, j - 1, L)) --j;
  while (j <= n && !node_free(m, j, L)) ++j;
  s.first_active = j;
  s.active_dofs = 2 * (n + 1 - j);
  s.dof_offset = 2 * j;
  if (j >= 1 && j <= n) {
    s.transition = j - 1;
    s.transition_free = node_past_exit(m, j, L);
    s.quasi_static = s.transition_free < (L_dot > 0.0 ? sv.quasi_static_deploy_length : sv.quasi_static_length);
  }
  return s;
}

std::vector<double> mesh_event_times(const Model& m) {
  if (m.drives[2].free) return {};  // the slide's motion is a state: simulate() finds them as it goes
  // Slide profiles are monotone, but sample anyway so any future profile works.
  std::vector<double> events;
  const double T = m.duration;
  const int samples = 2048;
  // Level 0: release; 1: quasi-static, counted inward only; 2: quasi-static
  // while deploying, counted outward only (a level matters in its own direction).
  const SolverDef& sv = m.solver;
  const double levels[3] = {sv.release_length, sv.quasi_static_length, sv.quasi_static_deploy_length};
  for (int li = 0; li < 3; ++li) {
    const double lev = levels[li];
    if (li > 0 && !(lev > sv.release_length)) continue;
    for (int j = 0; j <= m.beam.elements; ++j) {
      auto level = [&](double t) { return node_past_exit(m, j, evaluate(m.slide, t).q) - lev; };
      double t0 = 0.0, f0 = level(t0);
      for (int k = 1; k <= samples; ++k) {
        const double t1 = T * k / samples, f1 = level(t1);
        if ((f0 <= 0.0) != (f1 <= 0.0)) {
          double a = t0, b = t1, fa = f0;
          for (int it = 0; it < 200 && b - a > 0.0; ++it) {
            const double c = 0.5 * (a + b);
            if (c <= a || c >= b) break;
            const double fc = level(c);
            if ((fc <= 0.0) == (fa <= 0.0)) a = c, fa = fc; else b = c;
          }
          const double te = 0.5 * (a + b);
          const bool outward = evaluate(m.slide, te).qd > 0.0;
          const bool counts = li == 0 || (li == 1 ? !outward : outward);
          if (counts && inside_run(te, T)) events.push_back(te);
        }
        t0 = t1;
        f0 = f1;
      }
    }
  }
  std::sort(events.begin(), events.end());
  // Merge events closer than a step could resolve.
  std::vector<double> out;
  for (double e : events)
    if (out.empty() || e - out.back() > 1e-12 * std::max(1.0, T)) out.push_back(e);
  return out;
}

}  // namespace slidelink
