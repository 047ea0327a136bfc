#pragma once
// Node status on the fixed material mesh: frozen (inside/behind the exit),
// transition element, free. Nodes are numbered 0 (tail) .. n (tip).

#include <vector>

#include "core/model.hpp"

namespace slidelink {

struct MeshStatus {
  int first_active = 0;           // first node outside the hub; nodes >= it are free [0, n+1]
  int transition = -1;            // 0-based element with inner node frozen, outer free; -1 none
  double transition_free = 0.0;   // its free length eps = S_{i+1} - L_h [m]
  int active_dofs = 0;            // 2 (n + 1 - first_active)
  int dof_offset = 0;             // 2 first_active: global index of active DOF 0
  bool quasi_static = false;      // transition node condensed (eps < quasi_static_length, or _deploy_length while L grows)
};

// Status for free length L, changing at rate L_dot (its sign picks the
// quasi-static length). Node j is free when node_past_exit > release_length.
MeshStatus mesh_status(const Model& m, double L, double L_dot = 0.0);

// Within a segment the node sets are fixed but the transition element's free
// length moves with the beam: refresh it for free length L.
inline void update_free_length(const Model& m, MeshStatus& s, double L) {
  if (s.transition >= 0) s.transition_free = node_past_exit(m, s.first_active, L);
}

// Same nodes free and frozen, same transition element, both quasi-static or
// not: the status differs only by its transition_free.
inline bool same_nodes(const MeshStatus& a, const MeshStatus& b) {
  return a.first_active == b.first_active && a.transition == b.transition && a.quasi_static == b.quasi_static;
}

// Times in (0, T) at which some node crosses x1 = L_h + release_length or
// x1 = L_h + quasi_static_length (inward) or L_h + quasi_static_deploy_length
// (outward), sorted, from the slide profile (bisection to round-off). None
// for a force-driven slide: simulate() locates them during the run.
std::vector<double> mesh_event_times(const Model& m);

}  // namespace slidelink
