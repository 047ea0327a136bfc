#include "core/integrator.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace slidelink {

std::unique_ptr<Integrator> make_generalized_alpha(const Model& m);
std::unique_ptr<Integrator> make_dopri5(const Model& m);

namespace {
IntegratorFactory& factory_of(Method method) {
  static IntegratorFactory table[4] = {make_generalized_alpha, make_dopri5, nullptr, nullptr};
  return table[static_cast<int>(method)];
}
}  // namespace

void register_integrator(Method method, IntegratorFactory factory) { factory_of(method) = factory; }
bool has_integrator(Method method) { return factory_of(method) != nullptr; }

std::unique_ptr<Integrator> make_integrator(const Model& m) {
  if (IntegratorFactory f = factory_of(m.solver.method)) return f(m);
  throw std::runtime_error(std::string("solver.method ") + to_string(m.solver.method) +
                           " is not available in this build");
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
