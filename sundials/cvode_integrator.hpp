#pragma once
// SUNDIALS CVODE (variable-order BDF 1-5 or Adams-Moulton 1-12, Newton
// iteration) behind slidelink::Integrator: the library baseline of the
// work-precision benchmark (bench/work_precision.cpp).
//
// Form: first-order y = [q; v] (size 2N on the N active DOFs),
//   y' = [v; M^{-1}(f - D v - K q)]
// evaluated through core's Dynamics (banded assembly, factored M).
// Linear solver: SUNDenseMatrix + SUNLinSol_Dense with a user Jacobian
//   J = [[0, I], [-M^{-1} K, -M^{-1} D]]
// built column by column from the band matrices and the factored mass matrix
// (N banded solves, O(N^2)). The M^{-1} block is dense, so a band matrix
// cannot hold J; dense LU is O((2N)^3) per Newton-matrix setup: trivial at the
// paper's n = 4 (2N <= 20), ~1e7 flops at n = 64 (2N = 260), fine for a
// baseline. Tolerances: solver.rtol and solver.atol (scalar, on q and v alike,
// as dopri5). Each mesh segment re-initialises CVODE (CVodeReInit, or a new
// CVODE instance when the active size changes); steps are CV_ONE_STEP with the
// segment end as stop time; dense output is CVodeGetDky (the Nordsieck
// polynomial of the last step). The step loop allocates nothing; segment starts
// may (SUNDIALS objects are recreated when the active size changes).

#include <memory>

#include "core/integrator.hpp"

namespace slidelink {

// bdf = true: CV_BDF; false: CV_ADAMS.
std::unique_ptr<Integrator> make_cvode(const Model& m, bool bdf);

// Registers Method::cvode_bdf and Method::cvode_adams with core's integrator
// registry (idempotent). Call before loading cases that name them.
void register_sundials_integrators();

}  // namespace slidelink
