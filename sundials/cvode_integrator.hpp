#pragma once
// SUNDIALS CVODE (variable-order BDF 1-5 or Adams-Moulton 1-12, Newton
// iteration) behind slidelink::Integrator: the library baseline of the
// work-precision benchmark (bench/work_precision.cpp).
//
// Form: first-order y = [q; v] (size 2N on the N active DOFs),
//   y' = [v; M^{-1}(f - D v - K q)]
// evaluated through core's Dynamics (banded assembly, factored M).
// Jacobian J = [[0, I], [-M^{-1} K, -M^{-1} D]], held by a custom SUNMatrix
// as its band blocks M, D, K (A = alpha I + beta J: CVODE only zeroes, fills,
// copies and forms A = I - gamma J, all O(N) on that form), and a custom
// direct SUNLinearSolver (BandNewtonSolver below) that solves the Newton
// systems (I - gamma J) x = b exactly through one banded N x N LU: O(N) per
// setup and per solve, no dense 2N x 2N matrix, no M^{-1} block. CVODE's own
// direct-solver logic is unchanged (Jacobian reuse, setup every 20 steps or on
// a gamma change > 30 %, correction rescaling by 2/(1 + gamma/gamma_setup) for
// BDF, Newton convergence-rate memory), so the step sequence is that of CVODE
// with a dense solver, at band cost. Both BDF and Adams use Newton with it.
// (A SUNLINEARSOLVER_MATRIX_EMBEDDED solver would need no SUNMatrix, but
// CVODE 6 never calls its setup and resets the convergence-rate estimate every
// step, which costs extra Newton iterations: docs/integrators.md.)
// Tolerances: solver.rtol and solver.atol (scalar, on q and v alike, as
// dopri5). Each mesh segment re-initialises CVODE (CVodeReInit, or a new CVODE
// instance when the active size changes); steps are CV_ONE_STEP with the
// segment end as stop time; dense output is CVodeGetDky (the Nordsieck
// polynomial of the last step). The step loop allocates nothing; segment starts
// may (SUNDIALS objects are recreated when the active size changes, and
// CVODE's first step clones the Jacobian SUNMatrix).

#include <memory>

#include "core/integrator.hpp"

namespace slidelink {

// bdf = true: CV_BDF; false: CV_ADAMS.
std::unique_ptr<Integrator> make_cvode(const Model& m, bool bdf);

// Registers Method::cvode_bdf and Method::cvode_adams with core's integrator
// registry (idempotent). Call before loading cases that name them.
void register_sundials_integrators();

// CVODE's Newton matrix I - gamma J of the first-order form, solved through
// the second-order structure (the CVODE linear solver; public for the tests).
// On x = [x_q; x_v], (I - gamma J) x = b reads
//   x_q - gamma x_v = b_q,   M x_v + gamma (K x_q + D x_v) = M b_v,
// hence (M + gamma D + gamma^2 K) x_v = M b_v - gamma K b_q and
// x_q = b_q + gamma x_v. M + gamma D + gamma^2 K is banded with a positive
// definite symmetric part (M SPD, D skew, K positive for a stable beam), so
// BandMatrix factors it without pivoting. Allocates only in the constructor.
class BandNewtonSolver {
 public:
  explicit BandNewtonSolver(int capacity);  // capacity: the model's DOFs, 2(n+1)
  // Forms and factors M + gamma D + gamma^2 K (N x N; D null: zero). M and K
  // are kept by reference for solve(): unchanged and alive until the next
  // factor(). False if a pivot vanishes or is not finite.
  bool factor(const BandMatrix& M, const BandMatrix* D, const BandMatrix& K, double gamma);
  // x = (I - gamma J)^{-1} b, b and x of size 2N (distinct), after factor().
  void solve(const double* b, double* x) const;
  double gamma() const { return gamma_; }
  int size() const { return S_.size(); }

 private:
  const BandMatrix* M_ = nullptr;  // N x N mass at factor() [kg, kg m, kg m^2]
  const BandMatrix* K_ = nullptr;  // N x N stiffness at factor() [N/m ...]
  BandMatrix S_;                   // N x N, LU of M + gamma D + gamma^2 K [kg ...]
  mutable Eigen::VectorXd tmp_;    // N scratch (capacity 2(n+1))
  double gamma_ = 0.0;             // [s]
};

}  // namespace slidelink
