#pragma once
// Time integrators behind one small interface. A run is a sequence of
// segments with a fixed mesh status (their ends are the mesh events); an
// integrator steps inside a segment and interpolates its last step.

#include <memory>
#include <string>

#include "core/assemble.hpp"
#include "core/simulate.hpp"
#include "core/state.hpp"

namespace slidelink {

struct StepOutcome {
  bool ok = true;
  std::string cause;  // set only on failure
};

// The equations of one segment, shared by the integrators: the system the
// integrators see. With a quasi-static transition node (MeshStatus::
// quasi_static) its two DOFs are condensed out: the integrators step only the
// remaining ones (offset() / size()) and reconstruct() fills the node in.
//
// With free joints (docs/coupled-dynamics.md section 6) the integrated
// coordinates are the elastic ones followed by the free joints' values
// (Model::free_index order), and their accelerations come from the coupled
// solve: a bordered system, the banded elastic block plus one row and
// column per free joint.
class Dynamics {
 public:
  explicit Dynamics(const Model& m);
  // Assembles and factors M for the segment's mesh status.
  bool begin_segment(const MeshStatus& s);
  // D, K, f at time t (profiles -> assemble -> condense).
  // With a time-varying mass (free segment) M is re-assembled and, unless
  // factor_mass is false, re-factored: implicit integrators only multiply by M.
  void assemble_at(double t, bool factor_mass = true);
  // r = f - D v - K q on the integrated DOFs (call after assemble_at).
  void residual(const double* q, const double* v, double* r) const;
  // a = M^{-1} r in place.
  void solve_mass(double* r) const { Mf_.solve(r); }
  // The first-order form at time t (assembles there): y = [q; v] and
  // ydot = [v; M^{-1}(f - D v - K q)], each 2 size().
  void first_order_rhs(double t, const double* y, double* ydot);
  // The accelerations of the integrated coordinates q, v at time t (size()
  // each): M^{-1} r for kinematically driven runs, the coupled solve with
  // free joints. Assembles at t.
  void accelerations(double t, const double* q, const double* v, double* a);
  // The integrated coordinates (size() each) of a full-size elastic q, qd
  // and the joints p, pd: the inverse of reconstruct's layout.
  void gather(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::Vector3d& p,
              const Eigen::Vector3d& pd, double* yq, double* yv) const {
    const int off = offset(), Ne = elastic_size();
    for (int i = 0; i < Ne; ++i) yq[i] = q[off + i], yv[i] = qd[off + i];
    for (int k = 0; k < m_.free_joints; ++k) yq[Ne + k] = p[m_.free_index[k]], yv[Ne + k] = pd[m_.free_index[k]];
  }
  // Fills the condensed node of full-size q, qd from the rest at time t
  // (assembles at t); no-op without condensation. p, pd: the joints then
  // (free ones read; theta1, theta2, L).
  void reconstruct(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, const Eigen::Vector3d& p,
                   const Eigen::Vector3d& pd);
  void reconstruct(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) {
    reconstruct(t, q, qd, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  }
  // After accelerations() with free joints: the joints' accelerations
  // (theta1, theta2, L; prescribed ones from their profiles) [rad/s^2, m/s^2].
  const Eigen::Vector3d& joint_accelerations() const { return pdd_; }
  // And the coupled mass matrix there, [M, -C; -C^T, A] on the integrated
  // coordinates (consistent formulation; the paper's rows make it only
  // nearly symmetric): C (elastic x free) = dr/dp''_F, A (free x free, top
  // left of the 3 x 3) the free rows' own mass. What an implicit method's
  // iteration matrix borders the banded elastic block with.
  const Eigen::MatrixXd& coupling_columns() const { return C_; }
  // The coupled equations' residual at trial accelerations a (size() each,
  // free joints included): elastic rows M a_e - r(q, v, p''_F = a_F), free
  // rows Q_F(q, v, a) - tau_F [N, N m]. One assembly and one evaluation of
  // the rigid rows: what an implicit method iterates on (free joints only).
  void coupled_residual(double t, const double* q, const double* v, const double* a, double* R);
  const Eigen::Matrix3d& joint_mass() const { return A_; }
  // The latest time a coupled solve found the free joints' effective mass
  // (the Schur complement of the elastic block) not positive definite, -inf
  // if never: the equations have no unique accelerations there. The paper's
  // end-mass term can do this (docs/coupled-dynamics.md section 8).
  double singular_mass_time() const { return singular_t_; }

  const System& system() const { return cond_ ? red_ : full_; }
  // The condensed node's map q_o = y - X q_b at the last assembly (quasi-static segments).
  const Eigen::Matrix2d& condensed_X() const { return X_; }
  const Eigen::Vector2d& condensed_y() const { return y_; }
  const MeshStatus& mesh() const { return mesh_; }
  int elastic_size() const { return mesh_.active_dofs - cond_; }  // integrated elastic DOFs
  int size() const { return elastic_size() + m_.free_joints; }    // integrated coordinates
  int offset() const { return mesh_.dof_offset + cond_; }        // their first global index
  const Model& model() const { return m_; }

 private:
  void condense();
  // profiles or joints -> mesh status -> assemble (M too when it varies) -> condense.
  void assemble_kin(const Kinematics& k, bool factor_mass);
  // The coupled solve (accelerations() with free joints).
  void coupled_accelerations(double t, const double* q, const double* v, double* a);
  // Full-size elastic vector from the integrated elastic entries x (a
  // condensed node's entries from X: positions get y too when with_y).
  void expand(const double* x, Eigen::VectorXd& full, bool with_y) const;

  const Model& m_;
  System full_;        // M, D, K, f on all active DOFs at the last assembly
  System red_;         // the same without the condensed node (quasi-static segments)
  BandMatrix Mf_;      // factored mass matrix of the integrated DOFs
  MeshStatus mesh_;
  Kinematics kin_;
  int cond_ = 0;       // condensed DOFs: 2 in a quasi-static segment, else 0
  bool mass_varies_ = false;  // free-segment transition element: M depends on eps(t)
  Eigen::Matrix2d X_ = Eigen::Matrix2d::Zero();  // q_o = y - X q_b (node o condensed, b the next node) [1, m]
  Eigen::Vector2d y_ = Eigen::Vector2d::Zero();  // [m, rad]
  mutable Eigen::VectorXd tmp_ = Eigen::VectorXd::Zero(m_.dofs);  // N scratch
  // The coupled solve's workspace (free joints only; sized once).
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero(), pd_ = p_, pdd_ = p_;  // joints [rad, m] and rates
  Eigen::MatrixXd g_;                    // N x (1 + free): M^{-1} r at zero free accelerations, then per unit one
  Eigen::MatrixXd C_;                    // N x free: dr/dp''_F [kg, kg m ...]
  Eigen::Matrix3d A_ = Eigen::Matrix3d::Identity();  // free x free in the top left: the free rows' mass [kg m^2, kg ...]
  Eigen::VectorXd r0_;                   // N: r at zero free accelerations [N, N m]; coupled_residual's M a
  Eigen::VectorXd qf_, vf_, af_;         // 2(n+1) full-size elastic q, qd, qdd
  double singular_t_ = -INFINITY;        // see singular_mass_time() [s]
};

// The interface simulate() drives, and the per-segment workspace every method
// shares: the segment's equations (Dynamics), its time span, the last
// accepted step, the run's statistics, and the copies between the full-size
// State and the integrated DOFs (copy in at begin_segment, copy out and
// reconstruct the quasi-static node on accepting a step and on dense output).
// A method adds only its own arrays and its step.
class Integrator {
 public:
  virtual ~Integrator() = default;
  // Starts a segment ending at t_end from s (its mesh status already set).
  virtual StepOutcome begin_segment(const State& s, double t_end) = 0;
  // One accepted step, never past t_end.
  virtual StepOutcome step(State& s) = 0;
  // Dense output inside the last accepted step: full-size q, qd (2(n+1)).
  // Not const: a quasi-static node is reconstructed at t.
  virtual void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) = 0;
  const RunStats& stats() const { return stats_; }
  const Dynamics& dynamics() const { return dyn_; }
  // The joints at the last interpolate() (theta1, theta2, L and rates; free
  // joints from the dense output, prescribed from their profiles).
  const Eigen::Vector3d& interpolated_p() const { return ip_; }
  const Eigen::Vector3d& interpolated_pd() const { return ipd_; }
  // The accelerations at the last interpolate()'s time as the method itself
  // integrates them: full-size elastic qdd (frozen entries zero, a condensed
  // node -X q_b''), the joints' in pdd (prescribed ones from their profiles).
  // False when the method keeps none of its own; the caller then evaluates
  // the equations at the dense state (docs/joint-forces.md).
  virtual bool interpolated_accelerations(Eigen::VectorXd& qdd, Eigen::Vector3d& pdd) {
    (void)qdd, (void)pdd;
    return false;
  }

 protected:
  explicit Integrator(const Model& m)
      : m_(m), dyn_(m), oq_(Eigen::VectorXd::Zero(capacity(m))), ov_(oq_) {}
  // The most integrated coordinates a segment can have.
  static int capacity(const Model& m) { return m.dofs + m.free_joints; }

  // begin_segment's common part: the segment [s.t, t_end], M assembled and
  // factored for s.mesh, N_ set. Copy the state in with load().
  StepOutcome start_segment(const State& s, double t_end);
  // The integrated DOFs of s into q and v (N_ each).
  void load(const State& s, double* q, double* v) const;
  // The next trial step of an adaptive method from t_: the proposal h_prop
  // cut to land exactly on t_end_. Empty cause, or the failure (step-size
  // collapse below solver.h_min, the solver.max_steps limit).
  std::string trial_step(double h_prop, double& h) const;
  // h_prop cut to land exactly on the segment end (no limits checked).
  double cut_to_segment_end(double t, double h_prop) const;
  // Where an accepted step of size h from t_ ends: exactly t_end_ when it was cut to it.
  double step_end(double h) const { return h == t_end_ - t_ ? t_end_ : t_ + h; }
  // Accepts the step [t_, t_new] of size h: q, v (N_ each, the state at
  // t_new) go to s with the condensed node reconstructed, and the step is counted.
  void accept_step(double t_new, double h, const double* q, const double* v, State& s);
  // A segment with no integrated DOFs (the whole beam inside the hub): one
  // step to its end.
  void pass_empty_segment(State& s) { accept_step(t_end_, t_end_ - t_, nullptr, nullptr, s); }
  // Dense output: q, qd zeroed, fill(q, v) writes the N_ integrated DOFs
  // (pointers to their first entries), then the condensed node is
  // reconstructed at t.
  template <class Fill>
  void write_output(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Fill&& fill) {
    fill(oq_.data(), ov_.data());
    unpack(t, oq_.data(), ov_.data(), q, qd, ip_, ipd_);
  }
  // Integrated q, v (N_ each) at t into full-size q, qd and joints p, pd,
  // the condensed node reconstructed.
  void unpack(double t, const double* qi, const double* vi, Eigen::VectorXd& q, Eigen::VectorXd& qd,
              Eigen::Vector3d& p, Eigen::Vector3d& pd);
  // Integrated accelerations (N_) at t into full-size qdd and the joints' pdd
  // (after an unpack at t: the condensed node's map is the one there).
  void unpack_accelerations(double t, const double* ai, Eigen::VectorXd& qdd, Eigen::Vector3d& pdd) const;
  void record_step(double h) {
    ++stats_.steps;
    stats_.h_min = stats_.steps == 1 ? h : std::min(stats_.h_min, h);
    stats_.h_max = std::max(stats_.h_max, h);
  }

  const Model& m_;
  Dynamics dyn_;       // the segment's equations
  RunStats stats_;
  int N_ = 0;          // integrated DOFs of the segment
  double t_ = 0.0;     // time reached [s]
  double t_end_ = 0.0; // segment end [s]
  double t0_ = 0.0;    // start of the last accepted step [s]
  double h_last_ = 0.0;  // its size [s]
  Eigen::VectorXd oq_, ov_;  // capacity(): dense output of the integrated coordinates
  Eigen::Vector3d ip_ = Eigen::Vector3d::Zero(), ipd_ = ip_;  // joints at the last interpolate()
};

// The integrator the model's solver.method names. Methods implemented outside
// core (library baselines, sundials/) are added by an explicit
// register_integrator call at start-up (register_sundials_integrators());
// an unregistered method throws std::runtime_error.
std::unique_ptr<Integrator> make_integrator(const Model& m);
using IntegratorFactory = std::unique_ptr<Integrator> (*)(const Model&);
// Idempotent; core's own methods cannot be replaced.
void register_integrator(Method method, IntegratorFactory factory);
bool has_integrator(Method method);

// Checks a state after a step: NaN/Inf and blow-up (|w| beyond L_t, far
// outside linear beam theory). Empty string when healthy.
std::string check_state(const Model& m, const State& s);

}  // namespace slidelink
