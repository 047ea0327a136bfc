#include "core/integrator.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace slidelink {

std::unique_ptr<Integrator> make_generalized_alpha(const Model& m);
std::unique_ptr<Integrator> make_dopri5(const Model& m);
std::unique_ptr<Integrator> make_radau5(const Model& m);
std::unique_ptr<Integrator> make_radau9(const Model& m);

namespace {

// core's own methods; null for the library baselines, which are registered.
IntegratorFactory core_factory(Method method) {
  switch (method) {
    case Method::generalized_alpha: return make_generalized_alpha;
    case Method::dopri5: return make_dopri5;
    case Method::radau5: return make_radau5;
    case Method::radau9: return make_radau9;
    case Method::cvode_bdf:
    case Method::cvode_adams: return nullptr;
  }
  return nullptr;
}

struct Registration {
  Method method;
  IntegratorFactory make;
};
std::vector<Registration>& registry() {
  static std::vector<Registration> r;
  return r;
}

IntegratorFactory factory_of(Method method) {
  if (IntegratorFactory f = core_factory(method)) return f;
  for (const Registration& r : registry())
    if (r.method == method) return r.make;
  return nullptr;
}

}  // namespace

void register_integrator(Method method, IntegratorFactory factory) {
  if (core_factory(method)) return;
  for (Registration& r : registry())
    if (r.method == method) {
      r.make = factory;
      return;
    }
  registry().push_back({method, factory});
}
bool has_integrator(Method method) { return factory_of(method) != nullptr; }

std::unique_ptr<Integrator> make_integrator(const Model& m) {
  if (IntegratorFactory f = factory_of(m.solver.method)) return f(m);
  throw std::runtime_error(std::string("solver.method ") + to_string(m.solver.method) +
                           " is not available in this build");
}

StepOutcome Integrator::start_segment(const State& s, double t_end) {
  t_ = s.t;
  t_end_ = t_end;
  if (!dyn_.begin_segment(s.mesh)) return {false, "singular mass matrix"};
  N_ = dyn_.size();
  return {};
}

void Integrator::load(const State& s, double* q, double* v) const {
  const int off = dyn_.offset();
  for (int i = 0; i < N_; ++i) q[i] = s.q[off + i], v[i] = s.qd[off + i];
}

double Integrator::cut_to_segment_end(double t, double h_prop) const {
  double h = std::min(h_prop, t_end_ - t);
  if (t_end_ - (t + h) < 1e-9 * h) h = t_end_ - t;  // land exactly on the segment end
  return h;
}

std::string Integrator::trial_step(double h_prop, double& h) const {
  const SolverDef& sv = m_.solver;
  h = cut_to_segment_end(t_, h_prop);
  if (h < sv.h_min * std::max(1.0, std::abs(t_)) && t_end_ - t_ > h) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "step-size collapse (h = %.3g s < h_min)", h);
    return buf;
  }
  if (stats_.steps + stats_.rejected >= sv.max_steps) return "step limit reached";
  return {};
}

void Integrator::accept_step(double t_new, double h, const double* q, const double* v, State& s) {
  t0_ = t_;
  h_last_ = h;
  t_ = s.t = t_new;
  const int off = dyn_.offset();
  for (int i = 0; i < N_; ++i) s.q[off + i] = q[i], s.qd[off + i] = v[i];
  dyn_.reconstruct(s.t, s.q, s.qd);
  record_step(h);
}

std::string check_state(const Model& m, const State& s) {
  const double limit = m.beam.length;  // far outside small-deflection theory
  for (int i = 0; i < s.q.size(); ++i) {
    if (!std::isfinite(s.q[i]) || !std::isfinite(s.qd[i])) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "NaN or Inf in the elastic state (DOF %d)", i);
      return buf;
    }
    if (i % 2 == 0 && std::abs(s.q[i]) > limit) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "blow-up: deflection %.3g m at node %d exceeds the beam length", s.q[i],
                    i / 2);
      return buf;
    }
  }
  return {};
}

bool Dynamics::begin_segment(const MeshStatus& s) {
  mesh_ = s;
  cond_ = (s.quasi_static && s.active_dofs >= 4) ? 2 : 0;
  mass_varies_ = m_.segment && s.transition >= 0 && cond_ == 0;
  assemble_mass(m_, s, full_.M);
  // A quasi-static node is massless: its rows and columns of M go.
  if (cond_) red_.M.assign_tail(full_.M, cond_);
  Mf_ = cond_ ? red_.M : full_.M;  // same capacity: no allocation
  return Mf_.factor();
}

void Dynamics::assemble_at(double t, bool factor_mass) {
  kin_ = arm_kinematics(m_, t);
  update_free_length(m_, mesh_, kin_.L.q);
  if (mass_varies_) {
    assemble_mass(m_, mesh_, full_.M);
    if (factor_mass) {
      Mf_ = full_.M;
      Mf_.factor();
    }
  }
  assemble_dkf(m_, kin_, mesh_, full_);
  if (cond_) condense();
}

void Dynamics::condense() {
  // Node o (DOFs 0, 1) couples only to node b (DOFs 2, 3):
  //   K_oo q_o + K_ob q_b = f_o  =>  q_o = y - X q_b, X = K_oo^-1 K_ob, y = K_oo^-1 f_o,
  // and node b's rows get K_bb - K_bo X and f_b - K_bo y.
  const BandMatrix& K = full_.K;
  Eigen::Matrix2d Koo, Kob, Kbo;
  Koo << K(0, 0), K(0, 1), K(1, 0), K(1, 1);
  Kob << K(0, 2), K(0, 3), K(1, 2), K(1, 3);
  Kbo << K(2, 0), K(2, 1), K(3, 0), K(3, 1);
  const Eigen::Matrix2d Kinv = Koo.inverse();  // 2x2 closed form
  X_ = Kinv * Kob;
  y_ = Kinv * Eigen::Vector2d(full_.f[0], full_.f[1]);
  const Eigen::Matrix2d dK = Kbo * X_;
  const Eigen::Vector2d df = Kbo * y_;
  red_.K.assign_tail(full_.K, cond_);
  red_.D.assign_tail(full_.D, cond_);  // gyroscopic coupling to a massless node dropped
  red_.has_D = full_.has_D;
  const int N = size();
  for (int i = 0; i < N; ++i) red_.f[i] = full_.f[i + cond_];
  for (int a = 0; a < 2; ++a) {
    red_.f[a] -= df[a];
    for (int b = 0; b < 2; ++b) red_.K(a, b) -= dK(a, b);
  }
}

void Dynamics::first_order_rhs(double t, const double* y, double* ydot) {
  assemble_at(t);
  const int N = size();
  for (int i = 0; i < N; ++i) ydot[i] = y[N + i];
  residual(y, y + N, ydot + N);
  solve_mass(ydot + N);
}

void Dynamics::reconstruct(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) {
  if (!cond_) return;
  assemble_at(t);
  const int o = mesh_.dof_offset;
  const Eigen::Vector2d qb(q[o + 2], q[o + 3]), vb(qd[o + 2], qd[o + 3]);
  const Eigen::Vector2d qo = y_ - X_ * qb, vo = -X_ * vb;  // rate: quasi-static, X' neglected
  q[o] = qo[0], q[o + 1] = qo[1];
  qd[o] = vo[0], qd[o + 1] = vo[1];
}

void Dynamics::residual(const double* q, const double* v, double* r) const {
  const System& sys = system();
  const int N = size();
  sys.K.multiply(q, r);
  if (sys.has_D) {
    sys.D.multiply(v, tmp_.data());
    for (int i = 0; i < N; ++i) r[i] += tmp_[i];
  }
  for (int i = 0; i < N; ++i) r[i] = sys.f[i] - r[i];
}

}  // namespace slidelink
