#pragma once
// The spectral reference's basis on the stretched coordinate eta = x / L in
// [0, 1] (x from the hub exit): doubly integrated Legendre polynomials,
//   phi_k''(eta) = sqrt(2k + 1) P_k(2 eta - 1),  phi_k(0) = phi_k'(0) = 0,
// k = 0 .. P-1. They satisfy the clamp and nothing else (the tip conditions
// are natural), their curvatures are orthonormal (int phi_j'' phi_k'' = delta_jk),
// and they span every polynomial of degree <= P + 1 that is clamped at 0, so
// the static tip-load cubic is represented exactly. Derivatives are in eta.
// Shares no code with the FE model (core/element, core/segment).

#include <Eigen/Core>
#include <vector>

namespace slidelink::spectral {

// n-point Gauss-Legendre rule on [0, 1] (n >= 1), nodes ascending.
struct Quadrature {
  std::vector<double> x, w;
};
Quadrature gauss_legendre(int n);

// phi, phi', phi'' of all P functions at eta (each of size P).
struct BasisValues {
  Eigen::VectorXd phi, d1, d2;
};
BasisValues basis_at(int P, double eta);

// The constant integrals the equations recombine, over eta in [0, 1]:
struct BasisIntegrals {
  int P = 0;
  Eigen::MatrixXd M0;   // P x P: int phi phi^T
  Eigen::MatrixXd G;    // P x P: int (1 - eta) phi phi'^T   (transport by the stretching)
  Eigen::MatrixXd H;    // P x P: int (1 - eta)^2 phi' phi'^T
  Eigen::MatrixXd B0;   // P x P: int phi' phi'^T
  Eigen::MatrixXd B1;   // P x P: int (1 - eta) phi' phi'^T
  Eigen::MatrixXd B2;   // P x P: int (1 - eta^2) phi' phi'^T
  Eigen::VectorXd p;    // P: int phi
  Eigen::VectorXd r;    // P: int eta phi
  Eigen::VectorXd tip;        // P: phi(1)
  Eigen::VectorXd tip_slope;  // P: phi'(1)
  Eigen::VectorXd exit_curv;  // P: phi''(0)
  // int phi'' phi''^T is the identity (by construction).
};
// Exact for these polynomial integrands (Gauss with P + 4 points).
BasisIntegrals basis_integrals(int P);

}  // namespace slidelink::spectral
