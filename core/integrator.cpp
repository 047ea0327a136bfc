#include "core/integrator.hpp"

#include <cmath>
#include <cstdio>

namespace slidelink {

std::unique_ptr<Integrator> make_generalized_alpha(const Model& m);
std::unique_ptr<Integrator> make_dopri5(const Model& m);

std::unique_ptr<Integrator> make_integrator(const Model& m) {
  switch (m.solver.method) {
    case Method::generalized_alpha: return make_generalized_alpha(m);
    case Method::dopri5: return make_dopri5(m);
  }
  return nullptr;
}

std::string check_state(const Model& m, const State& s) {
  const double limit = 10.0 * m.beam.length;
  for (int i = 0; i < s.q.size(); ++i) {
    if (!std::isfinite(s.q[i]) || !std::isfinite(s.qd[i])) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "NaN or Inf in the elastic state (DOF %d)", i);
      return buf;
    }
    if (i % 2 == 0 && std::abs(s.q[i]) > limit) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "blow-up: deflection %.3g m at node %d exceeds 10 L_t", s.q[i],
                    i / 2);
      return buf;
    }
  }
  return {};
}

bool Dynamics::begin_segment(const MeshStatus& s) {
  mesh_ = s;
  assemble_mass(m_, s, sys_.M);
  Mf_ = sys_.M;  // same capacity: no allocation
  return Mf_.factor();
}

void Dynamics::residual(const double* q, const double* v, double* r) const {
  const int N = size();
  sys_.K.multiply(q, r);
  if (sys_.has_D) {
    sys_.D.multiply(v, tmp_.data());
    for (int i = 0; i < N; ++i) r[i] += tmp_[i];
  }
  for (int i = 0; i < N; ++i) r[i] = sys_.f[i] - r[i];
}

}  // namespace slidelink
