#include "sundials/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

static_assert(sizeof(sunrealtype) == sizeof(double), "slidelink needs SUNDIALS built with double precision");

namespace slidelink {

namespace {

class Cvode final : public Integrator {
 public:
  Cvode(const Model& m, bool bdf) : m_(m), dyn_(m), bdf_(bdf), col_(static_cast<size_t>(m.dofs), 0.0) {
    if (SUNContext_Create(nullptr, &ctx_) != 0) ctx_ = nullptr;
  }
  ~Cvode() override {
    release();
    if (ctx_) SUNContext_Free(&ctx_);
  }
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  StepOutcome begin_segment(const State& s, double t_end) override {
    if (!ctx_) return {false, "SUNContext_Create failed"};
    t_ = s.t;
    t_end_ = t_end;
    if (!dyn_.begin_segment(s.mesh)) return {false, "singular mass matrix"};
    N_ = dyn_.size();
    if (N_ == 0) return {};
    const int off = dyn_.offset();
    if (2 * N_ != n2_) {
      release();
      n2_ = 2 * N_;
      y_ = N_VNew_Serial(n2_, ctx_);
      dky_ = N_VNew_Serial(n2_, ctx_);
      if (!y_ || !dky_) return {false, "CVODE: N_VNew_Serial failed"};
      copy_in(s, off);
      mem_ = CVodeCreate(bdf_ ? CV_BDF : CV_ADAMS, ctx_);
      if (!mem_) return {false, "CVODE: CVodeCreate failed"};
      J_ = SUNDenseMatrix(n2_, n2_, ctx_);
      LS_ = SUNLinSol_Dense(y_, J_, ctx_);
      if (!J_ || !LS_) return {false, "CVODE: dense matrix or linear solver creation failed"};
      if (CVodeSetErrHandlerFn(mem_, &Cvode::on_error, this) != CV_SUCCESS ||
          CVodeInit(mem_, &Cvode::rhs, s.t, y_) != CV_SUCCESS ||
          CVodeSStolerances(mem_, m_.solver.rtol, m_.solver.atol) != CV_SUCCESS ||
          CVodeSetUserData(mem_, this) != CV_SUCCESS ||
          CVodeSetLinearSolver(mem_, LS_, J_) != CV_SUCCESS ||
          CVodeSetJacFn(mem_, &Cvode::jac) != CV_SUCCESS ||
          CVodeSetMaxNumSteps(mem_, -1) != CV_SUCCESS)  // our own limit: solver.max_steps
        return {false, "CVODE set-up failed: " + err_};
    } else {
      copy_in(s, off);
      if (CVodeReInit(mem_, s.t, y_) != CV_SUCCESS) return {false, "CVodeReInit failed: " + err_};
    }
    if (CVodeSetStopTime(mem_, t_end) != CV_SUCCESS) return {false, "CVodeSetStopTime failed: " + err_};
    return {};
  }

  StepOutcome step(State& s) override {
    if (N_ == 0) {
      record_step(t_end_ - t_);
      t_ = s.t = t_end_;
      return {};
    }
    if (stats_.steps + stats_.rejected >= m_.solver.max_steps) return {false, "step limit reached"};
    sunrealtype tret = t_;
    err_.clear();
    const int flag = CVode(mem_, t_end_, y_, &tret, CV_ONE_STEP);
    if (flag < 0)
      return {false, std::string("CVODE ") + CVodeGetReturnFlagName(flag) + (err_.empty() ? "" : ": " + err_)};
    const double t_prev = t_;
    t_ = (flag == CV_TSTOP_RETURN || tret >= t_end_) ? t_end_ : tret;
    const int off = dyn_.offset();
    const double* y = N_VGetArrayPointer(y_);
    for (int i = 0; i < N_; ++i) s.q[off + i] = y[i], s.qd[off + i] = y[N_ + i];
    s.t = t_;
    dyn_.reconstruct(s.t, s.q, s.qd);
    record_step(t_ - t_prev);
    long netf = 0, ncfn = 0, nfe = 0, nje = 0;
    CVodeGetNumErrTestFails(mem_, &netf);
    CVodeGetNumNonlinSolvConvFails(mem_, &ncfn);
    CVodeGetNumRhsEvals(mem_, &nfe);
    CVodeGetNumJacEvals(mem_, &nje);
    stats_.rejected = base_rejected_ + netf + ncfn;
    stats_.rhs_evals = base_evals_ + nfe + nje;
    return {};
  }

  void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) override {
    q.setZero();
    qd.setZero();
    if (N_ == 0) return;
    if (CVodeGetDky(mem_, std::min(t, t_), 0, dky_) != CV_SUCCESS) {
      q.setConstant(std::nan(""));  // outside the last step: a caller bug, made visible
      return;
    }
    const int off = dyn_.offset();
    const double* y = N_VGetArrayPointer(dky_);
    for (int i = 0; i < N_; ++i) q[off + i] = y[i], qd[off + i] = y[N_ + i];
    dyn_.reconstruct(t, q, qd);
  }

 private:
  void copy_in(const State& s, int off) {
    double* y = N_VGetArrayPointer(y_);
    for (int i = 0; i < N_; ++i) y[i] = s.q[off + i], y[N_ + i] = s.qd[off + i];
  }

  // Frees the SUNDIALS objects of the current size, keeping their counters.
  void release() {
    if (mem_) {
      long netf = 0, ncfn = 0, nfe = 0, nje = 0;
      CVodeGetNumErrTestFails(mem_, &netf);
      CVodeGetNumNonlinSolvConvFails(mem_, &ncfn);
      CVodeGetNumRhsEvals(mem_, &nfe);
      CVodeGetNumJacEvals(mem_, &nje);
      base_rejected_ += netf + ncfn;
      base_evals_ += nfe + nje;
      CVodeFree(&mem_);
    }
    if (LS_) SUNLinSolFree(LS_), LS_ = nullptr;
    if (J_) SUNMatDestroy(J_), J_ = nullptr;
    if (y_) N_VDestroy(y_), y_ = nullptr;
    if (dky_) N_VDestroy(dky_), dky_ = nullptr;
    n2_ = 0;
  }

  // y' = [v; M^{-1}(f - D v - K q)] at time t.
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Cvode*>(user);
    const int N = self->N_;
    const double* Y = N_VGetArrayPointer(y);
    double* F = N_VGetArrayPointer(ydot);
    self->dyn_.assemble_at(t);
    for (int i = 0; i < N; ++i) F[i] = Y[N + i];
    self->dyn_.residual(Y, Y + N, F + N);
    self->dyn_.solve_mass(F + N);
    return 0;
  }

  // J = [[0, I], [-M^{-1} K, -M^{-1} D]] at time t (the equations are linear in y).
  static int jac(sunrealtype t, N_Vector, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Cvode*>(user);
    const int N = self->N_, p = BandMatrix::p;
    self->dyn_.assemble_at(t);
    const System& sys = self->dyn_.system();
    SUNMatZero(J);
    for (int i = 0; i < N; ++i) SM_ELEMENT_D(J, i, N + i) = 1.0;
    double* c = self->col_.data();
    for (int pass = 0; pass < (sys.has_D ? 2 : 1); ++pass) {
      const BandMatrix& A = pass == 0 ? sys.K : sys.D;
      for (int j = 0; j < N; ++j) {
        std::fill(c, c + N, 0.0);
        for (int i = std::max(0, j - p); i <= std::min(N - 1, j + p); ++i) c[i] = -A(i, j);
        self->dyn_.solve_mass(c);
        for (int i = 0; i < N; ++i) SM_ELEMENT_D(J, N + i, pass * N + j) = c[i];
      }
    }
    return 0;
  }

  static void on_error(int code, const char*, const char* function, char* msg, void* user) {
    if (code >= 0) return;  // warnings: CVODE recovers by itself
    auto* self = static_cast<Cvode*>(user);
    self->err_ = std::string(function ? function : "") + ": " + (msg ? msg : "");
  }

  const Model& m_;
  Dynamics dyn_;
  bool bdf_;
  SUNContext ctx_ = nullptr;
  void* mem_ = nullptr;
  N_Vector y_ = nullptr;          // 2N: [q; v] on the active DOFs [m, rad, m/s, rad/s]
  N_Vector dky_ = nullptr;        // 2N: dense-output buffer
  SUNMatrix J_ = nullptr;         // 2N x 2N dense Jacobian [1/s, 1/s^2]
  SUNLinearSolver LS_ = nullptr;
  std::vector<double> col_;       // N scratch column (capacity 2(n+1))
  std::string err_;               // last CVODE error message
  int N_ = 0, n2_ = 0;
  double t_ = 0, t_end_ = 0;      // [s]
  long base_rejected_ = 0, base_evals_ = 0;  // counters of freed CVODE instances
};

std::unique_ptr<Integrator> make_bdf(const Model& m) { return make_cvode(m, true); }
std::unique_ptr<Integrator> make_adams(const Model& m) { return make_cvode(m, false); }

}  // namespace

std::unique_ptr<Integrator> make_cvode(const Model& m, bool bdf) { return std::make_unique<Cvode>(m, bdf); }

void register_sundials_integrators() {
  register_integrator(Method::cvode_bdf, &make_bdf);
  register_integrator(Method::cvode_adams, &make_adams);
}

}  // namespace slidelink
