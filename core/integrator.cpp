#include "core/integrator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "core/joint_forces.hpp"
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

void Integrator::load(const State& s, double* q, double* v) const { dyn_.gather(s.q, s.qd, s.p, s.pd, q, v); }

void Integrator::unpack(double t, const double* qi, const double* vi, Eigen::VectorXd& q, Eigen::VectorXd& qd,
                        Eigen::Vector3d& p, Eigen::Vector3d& pd) {
  const int off = dyn_.offset(), Ne = dyn_.elastic_size();
  q.setZero();
  qd.setZero();
  if (qi)
    for (int i = 0; i < Ne; ++i) q[off + i] = qi[i], qd[off + i] = vi[i];
  for (int k = 0; k < m_.free_joints; ++k) p[m_.free_index[k]] = qi[Ne + k], pd[m_.free_index[k]] = vi[Ne + k];
  prescribed_joints(m_, t, p, pd);
  dyn_.reconstruct(t, q, qd, p, pd);
}

void Integrator::unpack_accelerations(double t, const double* ai, Eigen::VectorXd& qdd, Eigen::Vector3d& pdd) const {
  const int off = dyn_.offset(), Ne = dyn_.elastic_size();
  qdd.setZero();
  for (int i = 0; i < Ne; ++i) qdd[off + i] = ai[i];
  if (off > dyn_.mesh().dof_offset && Ne >= 2)
    qdd.segment<2>(off - 2) = -dyn_.condensed_X() * Eigen::Vector2d(ai[0], ai[1]);
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), pd = p;
  pdd.setZero();
  for (int k = 0; k < m_.free_joints; ++k) pdd[m_.free_index[k]] = ai[Ne + k];
  prescribed_joints(m_, t, p, pd, &pdd);
}

double Integrator::cut_to_segment_end(double t, double h_prop) const {
  double h = std::min(h_prop, t_end_ - t);
  if (t_end_ - (t + h) < 1e-9 * h) h = t_end_ - t;  // land exactly on the segment end
  return h;
}

std::string Integrator::trial_step(double h_prop, double& h) const {
  const SolverDef& sv = m_.solver;
  h = cut_to_segment_end(t_, h_prop);
  // A proposal that is not a number (derivatives that overflowed) collapses too.
  if (!std::isfinite(h) || (h < sv.h_min * std::max(1.0, std::abs(t_)) && t_end_ - t_ > h)) {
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
  unpack(s.t, q, v, s.q, s.qd, s.p, s.pd);
  record_step(h);
}

std::string check_state(const Model& m, const State& s) {
  if (!s.p.allFinite() || !s.pd.allFinite()) return "NaN or Inf in the joint state";
  if (m.drives[2].free && !(s.p[2] > 0.0 && s.p[2] < m.beam.length)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the force-driven slide left the beam's range: free length %.6g m outside (0, %.6g) m",
                  s.p[2], m.beam.length);
    return buf;
  }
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

Dynamics::Dynamics(const Model& m)
    : m_(m), full_(m), red_(m), Mf_(m.dofs),
      g_(Eigen::MatrixXd::Zero(m.coupled ? m.dofs : 0, 1 + m.free_joints)),
      C_(Eigen::MatrixXd::Zero(m.coupled ? m.dofs : 0, m.free_joints)),
      r0_(Eigen::VectorXd::Zero(m.coupled ? m.dofs : 0)),
      qf_(Eigen::VectorXd::Zero(m.dofs)), vf_(qf_), af_(qf_) {}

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

void Dynamics::assemble_at(double t, bool factor_mass) { assemble_kin(arm_kinematics(m_, t), factor_mass); }

void Dynamics::assemble_kin(const Kinematics& k, bool factor_mass) {
  kin_ = k;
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
  const int N = elastic_size();
  for (int i = 0; i < N; ++i) red_.f[i] = full_.f[i + cond_];
  for (int a = 0; a < 2; ++a) {
    red_.f[a] -= df[a];
    for (int b = 0; b < 2; ++b) red_.K(a, b) -= dK(a, b);
  }
}

void Dynamics::first_order_rhs(double t, const double* y, double* ydot) {
  const int N = size();
  for (int i = 0; i < N; ++i) ydot[i] = y[N + i];
  accelerations(t, y, y + N, ydot + N);
}

void Dynamics::accelerations(double t, const double* q, const double* v, double* a) {
  if (m_.coupled) return coupled_accelerations(t, q, v, a);
  assemble_at(t);
  residual(q, v, a);
  solve_mass(a);
}

void Dynamics::expand(const double* x, Eigen::VectorXd& full, bool with_y) const {
  full.setZero();
  const int off = offset(), Ne = elastic_size();
  for (int i = 0; i < Ne; ++i) full[off + i] = x[i];
  if (!cond_) return;
  const Eigen::Vector2d xo = -X_ * Eigen::Vector2d(x[0], x[1]) + (with_y ? y_ : Eigen::Vector2d::Zero());
  full[off - 2] = xo[0], full[off - 1] = xo[1];
}

// Everything is affine in the accelerations (p'', q''): the elastic residual
// r = f - D v - K q in p'' (through f and K_g), the rigid rows Q in both. So
// with a0 = M^{-1} r(p''_F = 0) and g_k = M^{-1} r(e_k) - a0 (free joint k at
// unit acceleration), q'' = a0 + sum x_k g_k, and the free rows
// Q_F(x, q''(x)) = tau_F are a free x free system whose columns are
// Q(e_k, a0 + g_k) - Q(0, a0): 1 + free assemblies and inverse dynamics per
// evaluation, O(n). A quasi-static node keeps the map X, y of zero free
// accelerations (docs/coupled-dynamics.md section 6).
namespace {
// The free rows' effective mass S (free x free, top left) is symmetric
// positive definite for a Lagrangian with a positive kinetic energy: each
// LDL^T pivot of its symmetric part above 1e-6 of the largest diagonal.
bool effective_mass_definite(const Eigen::Matrix3d& S, int nF) {
  if (nF == 0) return true;  // solver.coupled with every joint prescribed
  Eigen::Matrix3d Ssym = 0.5 * (S + S.transpose());
  const double scale = Ssym.diagonal().head(nF).cwiseAbs().maxCoeff();
  for (int i = nF; i < 3; ++i) Ssym(i, i) = scale;  // unused rows (identity): out of the test
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(Ssym);
  for (int i = 0; i < 3; ++i)
    if (ldlt.vectorD()[i] <= 1e-6 * scale) return false;
  return true;
}
}  // namespace

void Dynamics::coupled_accelerations(double t, const double* q, const double* v, double* a) {
  const int Ne = elastic_size(), nF = m_.free_joints;
  for (int k = 0; k < nF; ++k) p_[m_.free_index[k]] = q[Ne + k], pd_[m_.free_index[k]] = v[Ne + k];
  prescribed_joints(m_, t, p_, pd_, &pdd_);
  for (int k = 0; k < nF; ++k) pdd_[m_.free_index[k]] = 0.0;
  const Kinematics k0 = arm_kinematics(m_, t, p_, pd_, pdd_);
  assemble_kin(k0, true);
  const Eigen::Matrix2d X0 = X_;
  const Eigen::Vector2d y0 = y_;
  double* a0 = g_.col(0).data();
  residual(q, v, a0);
  r0_.head(Ne) = g_.col(0).head(Ne);
  solve_mass(a0);
  expand(q, qf_, true);
  expand(v, vf_, false);
  expand(a0, af_, false);
  const JointForces base = joint_forces(m_, k0, mesh_, {qf_, vf_, af_});
  const Eigen::Vector3d Q0(base.torque1, base.torque2, base.slide_force);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();  // unused rows stay identity: their x is 0
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int k = 0; k < nF; ++k) {
    const int j = m_.free_index[k];
    pdd_[j] = 1.0;
    const Kinematics kk = arm_kinematics(m_, t, p_, pd_, pdd_);
    pdd_[j] = 0.0;
    assemble_dkf(m_, kk, mesh_, full_);  // M does not depend on the accelerations
    if (cond_) condense();
    double* gk = g_.col(1 + k).data();
    residual(q, v, gk);
    for (int i = 0; i < Ne; ++i) C_(i, k) = gk[i] - r0_[i];
    solve_mass(gk);
    for (int i = 0; i < Ne; ++i) gk[i] -= a0[i], tmp_[i] = a0[i] + gk[i];
    X_ = X0;  // the quasi-static node's map at zero free accelerations (see above)
    expand(tmp_.data(), af_, false);
    const JointForces Qk = joint_forces(m_, kk, mesh_, {qf_, vf_, af_});
    const Eigen::Vector3d dQ = Eigen::Vector3d(Qk.torque1, Qk.torque2, Qk.slide_force) - Q0;
    for (int r = 0; r < nF; ++r) S(r, k) = dQ[m_.free_index[r]];
    rhs[k] = m_.drives[j].force.at(t, p_[j], pd_[j]) - Q0[j];
  }
  X_ = X0, y_ = y0;
  // S = A + B G with B = -C^T (the reciprocity tests/test_joint_forces.cpp checks): A = S + C^T G.
  A_ = S;
  for (int r = 0; r < nF; ++r)
    for (int k = 0; k < nF; ++k) A_(r, k) += C_.col(r).head(Ne).dot(g_.col(1 + k).head(Ne));
  if (!effective_mass_definite(S, nF)) singular_t_ = t;
  const Eigen::Vector3d x = S.partialPivLu().solve(rhs);
  for (int i = 0; i < Ne; ++i) {
    double ai = a0[i];
    for (int k = 0; k < nF; ++k) ai += x[k] * g_(i, 1 + k);
    a[i] = ai;
  }
  for (int k = 0; k < nF; ++k) a[Ne + k] = x[k], pdd_[m_.free_index[k]] = x[k];
}

void Dynamics::coupled_residual(double t, const double* q, const double* v, const double* a, double* R) {
  const int Ne = elastic_size(), nF = m_.free_joints;
  for (int k = 0; k < nF; ++k) p_[m_.free_index[k]] = q[Ne + k], pd_[m_.free_index[k]] = v[Ne + k];
  prescribed_joints(m_, t, p_, pd_, &pdd_);
  for (int k = 0; k < nF; ++k) pdd_[m_.free_index[k]] = a[Ne + k];
  const Kinematics k = arm_kinematics(m_, t, p_, pd_, pdd_);
  assemble_kin(k, false);
  residual(q, v, R);
  system().M.multiply(a, r0_.data());
  for (int i = 0; i < Ne; ++i) R[i] = r0_[i] - R[i];
  expand(q, qf_, true);
  expand(v, vf_, false);
  expand(a, af_, false);
  const JointForces f = joint_forces(m_, k, mesh_, {qf_, vf_, af_});
  const double Q[3] = {f.torque1, f.torque2, f.slide_force};
  for (int c = 0; c < nF; ++c) {
    const int j = m_.free_index[c];
    R[Ne + c] = Q[j] - m_.drives[j].force.at(t, p_[j], pd_[j]);
  }
}

void Dynamics::reconstruct(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, const Eigen::Vector3d& p,
                           const Eigen::Vector3d& pd) {
  if (!cond_) return;
  Eigen::Vector3d pp = p, vv = pd, pdd = Eigen::Vector3d::Zero();
  if (m_.coupled) prescribed_joints(m_, t, pp, vv, &pdd);
  auto map_at = [&](double tt) {  // assembles at tt: X_, y_ there
    if (m_.coupled)  // the map at zero free accelerations, as the coupled solve uses it
      assemble_kin(arm_kinematics(m_, tt, pp + (tt - t) * vv, vv, pdd), true);
    else
      assemble_at(tt);
  };
  // The map's rates X', y' by a central difference: the node's rate on the
  // slow manifold. Without them a node leaving the quasi-static limit rang at
  // its element's frequency, which the joint forces felt (docs/joint-forces.md).
  constexpr double d = 1e-7;  // [s]
  map_at(t + d);
  const Eigen::Matrix2d Xp = X_;
  const Eigen::Vector2d yp = y_;
  map_at(t - d);
  const Eigen::Matrix2d Xd = (Xp - X_) / (2.0 * d);
  const Eigen::Vector2d yd = (yp - y_) / (2.0 * d);
  map_at(t);  // last: the assembly at t is what callers see
  const int o = mesh_.dof_offset;
  const Eigen::Vector2d qb(q[o + 2], q[o + 3]), vb(qd[o + 2], qd[o + 3]);
  const Eigen::Vector2d qo = y_ - X_ * qb, vo = yd - Xd * qb - X_ * vb;
  q[o] = qo[0], q[o + 1] = qo[1];
  qd[o] = vo[0], qd[o + 1] = vo[1];
}

void Dynamics::residual(const double* q, const double* v, double* r) const {
  const System& sys = system();
  const int N = elastic_size();
  sys.K.multiply(q, r);
  if (sys.has_D) {
    sys.D.multiply(v, tmp_.data());
    for (int i = 0; i < N; ++i) r[i] += tmp_[i];
  }
  for (int i = 0; i < N; ++i) r[i] = sys.f[i] - r[i];
}

}  // namespace slidelink
