#include "sundials/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include <algorithm>
#include <cmath>
#include <string>

static_assert(sizeof(sunrealtype) == sizeof(double), "slidelink needs SUNDIALS built with double precision");

namespace slidelink {

BandNewtonSolver::BandNewtonSolver(int capacity) : S_(capacity), tmp_(Eigen::VectorXd::Zero(capacity)) {}

bool BandNewtonSolver::factor(const BandMatrix& M, const BandMatrix* D, const BandMatrix& K, double gamma) {
  const int N = M.size(), p = BandMatrix::p;
  M_ = &M, K_ = &K, gamma_ = gamma;
  S_ = M;  // same capacity: a copy, no allocation
  const double g2 = gamma * gamma;
  for (int i = 0; i < N; ++i)
    for (int j = std::max(0, i - p); j <= std::min(N - 1, i + p); ++j)
      S_(i, j) += g2 * K(i, j) + (D ? gamma * (*D)(i, j) : 0.0);
  return S_.factor();
}

void BandNewtonSolver::solve(const double* b, double* x) const {
  const int N = S_.size();
  const double *bq = b, *bv = b + N;
  double *xq = x, *xv = x + N;
  M_->multiply(bv, xv);
  K_->multiply(bq, tmp_.data());
  for (int i = 0; i < N; ++i) xv[i] -= gamma_ * tmp_[i];
  S_.solve(xv);
  for (int i = 0; i < N; ++i) xq[i] = bq[i] + gamma_ * xv[i];
}

namespace {

// CVODE's Jacobian and Newton matrices as a SUNMatrix: A = alpha I + beta J,
// J = [[0, I], [-M^{-1} K, -M^{-1} D]] kept as its band blocks. The only
// operations CVODE's direct path uses (zero, fill through the Jacobian
// function, copy to and from its saved Jacobian, A = c A + I) are O(N) here.
struct JacobianBlocks {
  explicit JacobianBlocks(int capacity) : capacity(capacity), M(capacity), D(capacity), K(capacity) {}
  int capacity;                 // the model's DOFs, 2(n+1)
  BandMatrix M, D, K;           // N x N at the Jacobian's time (see System)
  bool has_D = false;
  double alpha = 0, beta = 0;   // A = alpha I + beta J [1, s]
};

JacobianBlocks& blocks(SUNMatrix A) { return *static_cast<JacobianBlocks*>(A->content); }

SUNMatrix new_jacobian_matrix(SUNContext ctx, int capacity) {
  SUNMatrix A = SUNMatNewEmpty(ctx);
  if (!A) return nullptr;
  A->content = new JacobianBlocks(capacity);
  A->ops->getid = [](SUNMatrix) { return SUNMATRIX_CUSTOM; };
  A->ops->clone = [](SUNMatrix A) { return new_jacobian_matrix(A->sunctx, blocks(A).capacity); };
  A->ops->destroy = [](SUNMatrix A) {
    delete &blocks(A);
    A->content = nullptr;
    SUNMatFreeEmpty(A);
  };
  A->ops->zero = [](SUNMatrix A) {
    blocks(A).alpha = blocks(A).beta = 0.0;  // the blocks only matter through beta
    return 0;
  };
  A->ops->copy = [](SUNMatrix A, SUNMatrix B) {
    blocks(B) = blocks(A);  // same capacity: no allocation
    return 0;
  };
  A->ops->scaleaddi = [](sunrealtype c, SUNMatrix A) {  // A = c A + I
    JacobianBlocks& J = blocks(A);
    J.alpha = c * J.alpha + 1.0, J.beta *= c;
    return 0;
  };
  return A;
}

// CVODE's linear solver (direct): setup factors the Newton matrix A = I - gamma J
// CVODE formed, solve applies it; the content is the Cvode's BandNewtonSolver.
SUNLinearSolver new_linear_solver(SUNContext ctx, BandNewtonSolver* solver) {
  SUNLinearSolver LS = SUNLinSolNewEmpty(ctx);
  if (!LS) return nullptr;
  LS->content = solver;
  LS->ops->gettype = [](SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; };
  LS->ops->getid = [](SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; };
  LS->ops->setup = [](SUNLinearSolver LS, SUNMatrix A) {
    const JacobianBlocks& J = blocks(A);
    if (J.alpha != 1.0) return SUNLS_ILL_INPUT;  // CVODE forms I - gamma J only
    auto* solver = static_cast<BandNewtonSolver*>(LS->content);
    // A failed pivot is recoverable: CVODE retries with a fresh Jacobian or a smaller step.
    return solver->factor(J.M, J.has_D ? &J.D : nullptr, J.K, -J.beta) ? SUNLS_SUCCESS : SUNLS_LUFACT_FAIL;
  };
  LS->ops->solve = [](SUNLinearSolver LS, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) {
    static_cast<const BandNewtonSolver*>(LS->content)->solve(N_VGetArrayPointer(b), N_VGetArrayPointer(x));
    return SUNLS_SUCCESS;
  };
  LS->ops->free = [](SUNLinearSolver LS) {
    LS->content = nullptr;  // the Cvode's, not ours
    SUNLinSolFreeEmpty(LS);
    return SUNLS_SUCCESS;
  };
  return LS;
}

class Cvode final : public Integrator {
 public:
  Cvode(const Model& m, bool bdf) : Integrator(m), bdf_(bdf), newton_(m.dofs) {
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
    if (StepOutcome o = start_segment(s, t_end); !o.ok) return o;
    if (N_ == 0) return {};
    if (2 * N_ != n2_) {
      release();
      n2_ = 2 * N_;
      y_ = N_VNew_Serial(n2_, ctx_);
      dky_ = N_VNew_Serial(n2_, ctx_);
      if (!y_ || !dky_) return {false, "CVODE: N_VNew_Serial failed"};
      load(s, N_VGetArrayPointer(y_), N_VGetArrayPointer(y_) + N_);
      mem_ = CVodeCreate(bdf_ ? CV_BDF : CV_ADAMS, ctx_);
      if (!mem_) return {false, "CVODE: CVodeCreate failed"};
      A_ = new_jacobian_matrix(ctx_, m_.dofs);
      LS_ = new_linear_solver(ctx_, &newton_);
      if (!A_ || !LS_) return {false, "CVODE: matrix or linear solver creation failed"};
      if (CVodeSetErrHandlerFn(mem_, &Cvode::on_error, this) != CV_SUCCESS ||
          CVodeInit(mem_, &Cvode::rhs, s.t, y_) != CV_SUCCESS ||
          CVodeSStolerances(mem_, m_.solver.rtol, m_.solver.atol) != CV_SUCCESS ||
          CVodeSetUserData(mem_, this) != CV_SUCCESS ||
          CVodeSetLinearSolver(mem_, LS_, A_) != CV_SUCCESS ||
          CVodeSetJacFn(mem_, &Cvode::jac) != CV_SUCCESS ||
          CVodeSetMaxNumSteps(mem_, -1) != CV_SUCCESS)  // our own limit: solver.max_steps
        return {false, "CVODE set-up failed: " + err_};
    } else {
      load(s, N_VGetArrayPointer(y_), N_VGetArrayPointer(y_) + N_);
      bank_counters();  // CVodeReInit zeroes CVODE's counters
      if (CVodeReInit(mem_, s.t, y_) != CV_SUCCESS) return {false, "CVodeReInit failed: " + err_};
    }
    if (CVodeSetStopTime(mem_, t_end) != CV_SUCCESS) return {false, "CVodeSetStopTime failed: " + err_};
    return {};
  }

  StepOutcome step(State& s) override {
    if (N_ == 0) {
      pass_empty_segment(s);
      return {};
    }
    if (stats_.steps + stats_.rejected >= m_.solver.max_steps) return {false, "step limit reached"};
    sunrealtype tret = t_;
    err_.clear();
    const int flag = CVode(mem_, t_end_, y_, &tret, CV_ONE_STEP);
    if (flag < 0)
      return {false, std::string("CVODE ") + CVodeGetReturnFlagName(flag) + (err_.empty() ? "" : ": " + err_)};
    const double t_new = (flag == CV_TSTOP_RETURN || tret >= t_end_) ? t_end_ : tret;
    const double* y = N_VGetArrayPointer(y_);
    accept_step(t_new, t_new - t_, y, y + N_, s);
    long rejected = 0, evals = 0;
    counters(rejected, evals);
    stats_.rejected = base_rejected_ + rejected;
    stats_.rhs_evals = base_evals_ + evals;
    return {};
  }

  void interpolate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd) override {
    if (N_ > 0 && CVodeGetDky(mem_, std::min(t, t_), 0, dky_) != CV_SUCCESS) {
      q.setConstant(std::nan(""));  // outside the last step: a caller bug, made visible
      qd.setZero();
      return;
    }
    write_output(t, q, qd, [&](double* qo, double* vo) {
      const double* y = N_ > 0 ? N_VGetArrayPointer(dky_) : nullptr;
      for (int i = 0; i < N_; ++i) qo[i] = y[i], vo[i] = y[N_ + i];
    });
  }

 private:
  // Rejected steps (error test and Newton failures) and assemblies (rhs and
  // Jacobian evaluations) of the current CVODE instance.
  void counters(long& rejected, long& evals) const {
    long netf = 0, ncfn = 0, nfe = 0, nje = 0;
    CVodeGetNumErrTestFails(mem_, &netf);
    CVodeGetNumNonlinSolvConvFails(mem_, &ncfn);
    CVodeGetNumRhsEvals(mem_, &nfe);
    CVodeGetNumJacEvals(mem_, &nje);
    rejected = netf + ncfn;
    evals = nfe + nje;
  }
  // Adds the current instance's counters to the base before CVODE drops them.
  void bank_counters() {
    long rejected = 0, evals = 0;
    counters(rejected, evals);
    base_rejected_ += rejected;
    base_evals_ += evals;
  }

  // Frees the SUNDIALS objects of the current size, keeping their counters.
  void release() {
    if (mem_) {
      bank_counters();
      CVodeFree(&mem_);
    }
    if (LS_) SUNLinSolFree(LS_), LS_ = nullptr;
    if (A_) SUNMatDestroy(A_), A_ = nullptr;
    if (y_) N_VDestroy(y_), y_ = nullptr;
    if (dky_) N_VDestroy(dky_), dky_ = nullptr;
    n2_ = 0;
  }

  // y' = [v; M^{-1}(f - D v - K q)] at time t.
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    static_cast<Cvode*>(user)->dyn_.first_order_rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    return 0;
  }

  // J at time t as its band blocks (the equations are linear in y).
  static int jac(sunrealtype t, N_Vector, N_Vector, SUNMatrix A, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Cvode*>(user);
    self->dyn_.assemble_at(t);
    const System& sys = self->dyn_.system();
    JacobianBlocks& J = blocks(A);
    J.M = sys.M, J.K = sys.K;  // same capacity: copies, no allocation
    J.has_D = sys.has_D;
    if (sys.has_D) J.D = sys.D;
    J.alpha = 0.0, J.beta = 1.0;
    return 0;
  }

  static void on_error(int code, const char*, const char* function, char* msg, void* user) {
    if (code >= 0) return;  // warnings: CVODE recovers by itself
    auto* self = static_cast<Cvode*>(user);
    self->err_ = std::string(function ? function : "") + ": " + (msg ? msg : "");
  }

  bool bdf_;
  SUNContext ctx_ = nullptr;
  void* mem_ = nullptr;
  N_Vector y_ = nullptr;          // 2N: [q; v] on the active DOFs [m, rad, m/s, rad/s]
  N_Vector dky_ = nullptr;        // 2N: dense-output buffer
  SUNMatrix A_ = nullptr;         // 2N x 2N Jacobian / Newton matrix as N x N band blocks (JacobianBlocks)
  SUNLinearSolver LS_ = nullptr;  // direct, wraps newton_
  BandNewtonSolver newton_;       // LU of the last Newton matrix CVODE set up
  std::string err_;               // last CVODE error message
  int n2_ = 0;                    // size of the SUNDIALS objects (2 N_ when created)
  long base_rejected_ = 0, base_evals_ = 0;  // counters of freed or re-initialised CVODE instances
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
