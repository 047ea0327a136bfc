#include "core/model.hpp"

#include <algorithm>
#include <stdexcept>

#include "core/mesh.hpp"

namespace slidelink {

namespace {
void sort_unique(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}
}  // namespace

const char* to_string(Formulation f) { return f == Formulation::paper ? "paper" : "consistent"; }

const char* to_string(TransitionElement t) {
  return t == TransitionElement::free_segment ? "free_segment" : "full_length";
}

const char* to_string(Discretisation d) { return d == Discretisation::spectral ? "spectral" : "fe"; }

const char* to_string(Method m) {
  switch (m) {
    case Method::generalized_alpha: return "generalized_alpha";
    case Method::dopri5: return "dopri5";
    case Method::cvode_bdf: return "cvode_bdf";
    case Method::cvode_adams: return "cvode_adams";
    case Method::radau5: return "radau5";
    case Method::radau9: return "radau9";
  }
  return "?";
}

void compile(Model& m) {
  if (m.beam.elements < 1) throw std::invalid_argument("beam.elements must be >= 1");
  m.element_length = m.beam.length / m.beam.elements;
  m.release_length =
      m.solver.release_length > 0.0 ? m.solver.release_length : 1e-3 * m.element_length;
  m.quasi_static_length = m.solver.quasi_static_length >= 0.0 ? m.solver.quasi_static_length
                                                               : 0.05 * m.element_length;
  m.quasi_static_deploy_length = m.solver.quasi_static_deploy_length >= 0.0 ? m.solver.quasi_static_deploy_length
                                                                             : 0.1 * m.quasi_static_length;
  m.nodes = m.beam.elements + 1;
  m.dofs = 2 * m.nodes;
  m.em = element_matrices(m.beam.mass_per_length, m.beam.EI, m.element_length);
  m.segment = m.beam.transition == TransitionElement::free_segment;
  m.rotates = !is_static(m.theta1) || !is_static(m.theta2);
  m.has_gravity = m.gravity.squaredNorm() > 0.0;
  m.mesh_events = mesh_event_times(m);
  m.profile_breaks.clear();
  for (const Profile* p : {&m.theta1, &m.theta2, &m.slide}) profile_breaks(*p, m.duration, m.profile_breaks);
  sort_unique(m.profile_breaks);
  m.segment_ends = m.mesh_events;
  m.segment_ends.insert(m.segment_ends.end(), m.profile_breaks.begin(), m.profile_breaks.end());
  sort_unique(m.segment_ends);
}

}  // namespace slidelink
