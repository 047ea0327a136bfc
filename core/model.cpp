#include "core/model.hpp"

#include <algorithm>
#include <cassert>

#include "core/mesh.hpp"

namespace slidelink {

namespace {
void sort_unique(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

template <class E, std::size_t N>
const char* name_in(const EnumName<E> (&table)[N], E value) {
  for (const auto& [name, v] : table)
    if (v == value) return name;
  return "?";
}
}  // namespace

const char* to_string(Formulation f) { return name_in(kFormulationNames, f); }
const char* to_string(TransitionElement t) { return name_in(kTransitionNames, t); }
const char* to_string(Discretisation d) { return name_in(kDiscretisationNames, d); }
const char* to_string(Method m) { return name_in(kMethodNames, m); }
const char* to_string(StageSolve s) { return name_in(kStageSolveNames, s); }

namespace {
std::vector<double> breaks_of(const CaseDef& c) {
  std::vector<double> b;
  for (const Profile* p : {&c.theta1, &c.theta2, &c.slide}) profile_breaks(*p, c.duration, b);
  for (const JointDrive& d : c.drives)
    if (d.free) force_breaks(d.force, c.duration, b);
  sort_unique(b);
  return b;
}

int count_free(const JointDrives& d) {
  int n = 0;
  for (const JointDrive& j : d) n += j.free;
  return n;
}
std::array<int, 3> index_free(const JointDrives& d) {
  std::array<int, 3> idx{-1, -1, -1};
  int n = 0;
  for (int j = 0; j < 3; ++j)
    if (d[j].free) idx[n++] = j;
  return idx;
}

std::vector<double> merged(std::vector<double> a, const std::vector<double>& b) {
  a.insert(a.end(), b.begin(), b.end());
  sort_unique(a);
  return a;
}
}  // namespace

Model::Model(CaseDef c)
    : CaseDef(std::move(c)),
      element_length(beam.length / beam.elements),
      nodes(beam.elements + 1),
      dofs(2 * nodes),
      em(element_matrices(beam.mass_per_length, beam.EI, element_length)),
      segment(beam.transition == TransitionElement::free_segment),
      rotates(!is_static(theta1) || !is_static(theta2) || drives[0].free || drives[1].free),
      free_joints(count_free(drives)),
      free_index(index_free(drives)),
      coupled(free_joints > 0 || solver.coupled),
      mesh_events(mesh_event_times(*this)),  // reads only the members above
      profile_breaks(breaks_of(*this)),
      segment_ends(merged(mesh_events, profile_breaks)) {
  assert(beam.elements >= 1 && beam.length > 0.0);
  assert(solver.release_length > 0.0 && solver.release_length < element_length);
}

}  // namespace slidelink
