#pragma once
// Time integration of the spectral reference: s-stage Radau IIA collocation
// (order 2s - 1, L-stable) on the dense linear system M a'' + D a' + K a = f,
// written for it alone (it shares no code with core/radau.cpp, so the two
// discretisations meet only in their answers). The equations are linear, so
// the stage equations are solved exactly (no Newton): one dense LU of the
// s P x s P stage-acceleration system per step. Step size from the embedded
// order-s estimate of Hairer & Wanner (IV.8), filtered through
// (I - h gamma0 J)^-1 so that stiff components do not inflate it, measured
// on the displacement field in the L2 norm over eta.

#include <Eigen/Core>
#include <Eigen/LU>
#include <vector>

namespace slidelink::spectral {

struct RadauTableau {
  int s = 0;
  Eigen::VectorXd c;   // s nodes in (0, 1], c_s = 1
  Eigen::MatrixXd A;   // s x s
  Eigen::MatrixXd A2;  // A * A
  Eigen::VectorXd e;   // s: b_hat - b of the embedded formula
  double gamma0 = 0;   // the real eigenvalue of A (weight of f(t0, y0) in the embedded formula)
};
// s odd, 1 <= s <= 9 (an odd s has a real eigenvalue of A).
RadauTableau radau_tableau(int s);

}  // namespace slidelink::spectral
