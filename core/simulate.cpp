#include "core/simulate.hpp"

#include <cmath>
#include <cstdio>

#include "core/assemble.hpp"
#include "core/integrator.hpp"
#include "core/joint_forces.hpp"
#include "core/shape.hpp"
#include "core/spectral/simulate.hpp"
#include "core/statics.hpp"

namespace slidelink {

State initial_state(const Model& m) {
  State s;
  s.t = 0.0;
  const JointValue L0 = evaluate(m.slide, 0.0);
  s.mesh = mesh_status(m, L0.q, L0.qd);
  s.qd = Eigen::VectorXd::Zero(m.dofs);
  s.q = Eigen::VectorXd::Zero(m.dofs);
  const JointValue p0[3] = {evaluate(m.theta1, 0.0), evaluate(m.theta2, 0.0), L0};  // free: start, rate
  for (int j = 0; j < 3; ++j) s.p[j] = p0[j].q, s.pd[j] = p0[j].qd;
  if (m.initial_tip_deflection != 0.0 && s.mesh.active_dofs > 0) {
    const Eigen::VectorXd unit = static_tip_load(m, s.mesh, 1.0);
    s.q = unit * (m.initial_tip_deflection / unit[m.dofs - 2]);
  }
  return s;
}

namespace {

// Status of the segment [a, b], from its midpoint so that round-off at the
// event instants cannot pick the wrong side.
MeshStatus segment_status(const Model& m, double a, double b) {
  const JointValue L = evaluate(m.slide, 0.5 * (a + b));
  return mesh_status(m, L.q, L.qd);
}

// A node that entered the hub is held straight: zero its DOFs and rates.
// (A node released from a free segment starts at rest too; giving it the
// segment's field and material rates at its position instead changed no
// digit of fig04 at n = 8..64: the stiff short segment relaxes it at once.)
void freeze_entered(State& s, const MeshStatus& next) {
  for (int i = 0; i < next.dof_offset; ++i) s.q[i] = 0.0, s.qd[i] = 0.0;
  s.mesh = next;
}

// The accelerations at a sample time, for the inverse dynamics. Its own
// Dynamics: the integrator's last assembly is part of its state.
class SampleAccelerations {
 public:
  explicit SampleAccelerations(const Model& m)
      : m_(m), dyn_(m), y_(Eigen::VectorXd::Zero(3 * (m.dofs + 3))), qdd_(Eigen::VectorXd::Zero(m.dofs)) {}
  void begin_segment(const MeshStatus& s) { ready_ = dyn_.begin_segment(s); }
  // q, qd full size at t, with the joints p, pd; the elastic result full
  // size, frozen entries zero, the joints' in pdd(). A quasi-static
  // (massless) node follows its neighbour: q_o'' = -X q_b'' (the rates of
  // its map X, y are left out).
  const Eigen::VectorXd& at(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::Vector3d& p,
                            const Eigen::Vector3d& pd) {
    qdd_.setZero();
    pdd_.setZero();
    prescribed_joints(m_, t, p_ = p, pd_ = pd, &pdd_);
    const int N = dyn_.size(), Ne = dyn_.elastic_size(), off = dyn_.offset();
    if (!ready_ || N == 0) return qdd_;
    double *yq = y_.data(), *yv = yq + N, *a = yv + N;
    dyn_.gather(q, qd, p, pd, yq, yv);
    dyn_.accelerations(t, yq, yv, a);
    for (int i = 0; i < Ne; ++i) qdd_[off + i] = a[i];
    if (off > dyn_.mesh().dof_offset)
      qdd_.segment<2>(off - 2) = -dyn_.condensed_X() * Eigen::Vector2d(a[0], a[1]);
    if (m_.free_joints) pdd_ = dyn_.joint_accelerations();
    return qdd_;
  }
  const Eigen::Vector3d& pdd() const { return pdd_; }

 private:
  const Model& m_;
  Dynamics dyn_;
  Eigen::VectorXd y_;    // 3 capacity: integrated q, v and their accelerations
  Eigen::VectorXd qdd_;  // 2(n+1): elastic accelerations [m/s^2, rad/s^2]
  Eigen::Vector3d p_, pd_, pdd_ = Eigen::Vector3d::Zero();  // joints [rad, m], rates, accelerations
  bool ready_ = false;
};

// A force-driven slide's mesh event inside the step [a, b] of integ, whose
// end has a status other than `old`: the first time its dense output of
// (L, L') gives another status, by bisection to round-off. Returns a time
// on the new side (q, qd: scratch).
double locate_mesh_event(const Model& m, Integrator& integ, double a, double b, const MeshStatus& old,
                         Eigen::VectorXd& q, Eigen::VectorXd& qd) {
  for (int it = 0; it < 200; ++it) {
    const double c = 0.5 * (a + b);
    if (c <= a || c >= b || b - a <= 1e-14 * std::max(1.0, b)) break;
    integ.interpolate(c, q, qd);
    if (same_nodes(mesh_status(m, integ.interpolated_p()[2], integ.interpolated_pd()[2]), old)) a = c;
    else b = c;
  }
  return b;
}

std::string at_time(const std::string& cause, double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " at t = %.9g s", t);
  return cause + buf;
}

}  // namespace

void BucklingWatch::update(const Model& m, double time) { update(m, arm_kinematics(m, time)); }

void BucklingWatch::update(const Model& m, const Kinematics& k) {
  const AxialLoad a = exit_axial_load(m, k);
  if (a.buckling_ratio > ratio) ratio = a.buckling_ratio, t = k.t, load = a;
}

std::string BucklingWatch::classify(const std::string& cause) const {
  char buf[256];
  if (ratio > 1.0) {
    std::snprintf(buf, sizeof buf,
                  "physical instability: axial compression %.4g N at the exit exceeded the buckling "
                  "load %.4g N (ratio %.3g, worst at t = %.6g s); then ",
                  -load.tension, load.critical, ratio, t);
    return buf + cause;
  }
  std::snprintf(buf, sizeof buf, "numerical failure (axial load stayed below buckling: ratio %.3g): ", ratio);
  return buf + cause;
}

void BucklingWatch::report(const std::string& cause, RunResult& res) const {
  res.ok = false;
  res.failure = classify(cause);
  res.physical = ratio > 1.0;
}

void BucklingWatch::summarise(RunResult& res) const {
  res.buckling_ratio = ratio;
  res.buckling_t = t;
}

RunResult simulate(const Model& m, double interval, const Observer& observe) {
  if (m.beam.discretisation == Discretisation::spectral) return spectral::simulate(m, interval, observe);
  auto integ = make_integrator(m);
  return simulate(m, interval, observe, *integ);
}

RunResult simulate(const Model& m, double interval, const Observer& observe, Integrator& integ) {
  RunResult res;
  State s = initial_state(m);

  const double T = m.duration;
  const long n_samples = static_cast<long>(std::floor(T / interval + 1e-9)) + 1;
  long next = 0;
  Eigen::VectorXd qs = Eigen::VectorXd::Zero(m.dofs), vs = qs;  // sample buffers
  SampleAccelerations acc(m);
  double work = 0.0, p_last = 0.0, t_last = 0.0;  // joint work so far, the last sample's power and time
  Eigen::VectorXd as = qs;  // the integrator's own accelerations at a sample
  Eigen::Vector3d pdds = Eigen::Vector3d::Zero();
  auto emit = [&](double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::Vector3d& p,
                  const Eigen::Vector3d& pd, bool own) {
    const bool use_own = own && integ.interpolated_accelerations(as, pdds);
    const Eigen::VectorXd& qdd = use_own ? as : acc.at(t, q, v, p, pd);
    const Eigen::Vector3d& pdd = use_own ? pdds : acc.pdd();
    const Kinematics k = m.free_joints ? arm_kinematics(m, t, p, pd, pdd) : arm_kinematics(m, t);
    MeshStatus ms = s.mesh;
    update_free_length(m, ms, k.L.q);
    Sample smp{t, &k, &ms, &q, &v};
    smp.tip_deflection = q[m.dofs - 2];
    smp.tip_slope = q[m.dofs - 1];
    smp.elastic_energy = elastic_energy(m, ms, q, v, k.L.qd);
    smp.exit_curvature = shape_at(m, q, m.beam.length - k.L.q + 1e-9 * m.element_length, k.L.q).curv;
    const InverseDynamics id = inverse_dynamics(m, k, ms, {q, v, qdd});
    smp.joints = id.joints;
    if (use_own) {  // a free joint exerts its law: the equation the step solved, not its interpolant's residue
      double* col[3] = {&smp.joints.torque1, &smp.joints.torque2, &smp.joints.slide_force};
      for (int j = 0; j < 3; ++j)
        if (m.drives[j].free) *col[j] = m.drives[j].force.at(t, p[j], pd[j]);
    }
    smp.energy = id.energy;
    const double power = smp.joints.power(k);
    if (t > 0.0) work += 0.5 * (power + p_last) * (t - t_last);
    p_last = power, t_last = t;
    smp.joint_work = work;
    observe(smp);
  };
  if (observe) {
    acc.begin_segment(s.mesh);
    emit(0.0, s.q, s.qd, s.p, s.pd, false);
  }
  next = 1;

  bool singular = false;  // a failed step met a singular coupled mass matrix
  BucklingWatch buckling;
  buckling.update(m, 0.0);
  const auto& ev = m.segment_ends;
  const size_t n_seg = ev.size() + 1;
  // A force-driven slide's mesh events are not known in advance: a step
  // that ends with another node status is cut back to the event
  // (locate_mesh_event) and a segment starts there (docs/coupled-dynamics.md section 7).
  const bool free_slide = m.drives[2].free;
  if (free_slide) res.slide_events.reserve(RunResult::kMaxEventTimes);
  auto start_segment = [&](double t_b) {
    StepOutcome o = integ.begin_segment(s, t_b);
    if (observe) acc.begin_segment(s.mesh);
    ++res.stats.segments;
    return o;
  };
  for (size_t g = 0; g < n_seg; ++g) {
    const double t_a = g == 0 ? 0.0 : ev[g - 1];
    const double t_b = g + 1 < n_seg ? ev[g] : T;
    freeze_entered(s, free_slide ? mesh_status(m, s.p[2], s.pd[2]) : segment_status(m, t_a, t_b));
    s.t = t_a;
    StepOutcome o = start_segment(t_b);
    // The step loop: each step is profiles -> assemble -> solve -> integrate.
    while (o.ok && s.t < t_b) {
      const double t_prev = s.t;
      o = integ.step(s);
      if (!o.ok) {
        // The step's own evaluations found no unique accelerations: that is
        // the cause, whatever the axial load did after it.
        if (m.coupled && integ.dynamics().singular_mass_time() >= t_prev) singular = true;
        break;
      }
      if (m.free_joints)  // the joints' accelerations of the step's last evaluation (dopri5: its end)
        buckling.update(m, arm_kinematics(m, s.t, s.p, s.pd, integ.dynamics().joint_accelerations()));
      else
        buckling.update(m, s.t);
      const std::string bad = check_state(m, s);
      if (!bad.empty()) o = {false, bad};
      double t_until = s.t;  // this step's samples end here
      const bool event = o.ok && free_slide && !same_nodes(mesh_status(m, s.p[2], s.pd[2]), s.mesh);
      if (event) t_until = locate_mesh_event(m, integ, t_prev, s.t, s.mesh, qs, vs);
      // Samples inside the step come from dense output.
      while (o.ok && next < n_samples) {
        const double ts = std::min(T, next * interval);
        if (ts > t_until * (1.0 + 1e-14) + 1e-14) break;
        if (observe) {
          integ.interpolate(std::min(ts, t_until), qs, vs);
          emit(ts, qs, vs, integ.interpolated_p(), integ.interpolated_pd(), true);
        }
        ++next;
      }
      if (event) {  // the run goes on from the event, in the new status
        integ.interpolate(t_until, s.q, s.qd);
        s.p = integ.interpolated_p(), s.pd = integ.interpolated_pd();
        s.t = t_until;
        if (res.slide_events.size() < RunResult::kMaxEventTimes) res.slide_events.push_back(t_until);
        freeze_entered(s, mesh_status(m, s.p[2], s.pd[2]));
        o = start_segment(t_b);
      }
    }
    if (!o.ok && singular) {
      res.ok = false;
      res.failure = at_time("the model has no unique accelerations: the coupled mass matrix lost positive definiteness",
                            integ.dynamics().singular_mass_time()) +
                    (m.formulation == Formulation::paper
                         ? " (the paper formulation's end-mass shortening 1/2 L w'_tip^2 does this: docs/coupled-dynamics.md section 8)"
                         : "") +
                    "; then " + at_time(o.cause, s.t);
      break;
    }
    if (!o.ok) {
      buckling.report(at_time(o.cause, s.t), res);
      break;
    }
  }
  res.t_end = s.t;
  buckling.summarise(res);
  const int segments = res.stats.segments;  // counted here, not by the integrator
  res.stats = integ.stats();
  res.stats.segments = segments;
  return res;
}

}  // namespace slidelink
