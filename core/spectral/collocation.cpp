#include "core/spectral/collocation.hpp"

#include <Eigen/Eigenvalues>
#include <cassert>
#include <cmath>

namespace slidelink::spectral {

namespace {

// P_s(2x - 1) - P_{s-1}(2x - 1): its zeros are the Radau IIA nodes.
double radau_poly(int s, double x) {
  const double y = 2.0 * x - 1.0;
  double p0 = 1.0, p1 = y;
  for (int j = 1; j < s; ++j) {
    const double p2 = ((2 * j + 1) * y * p1 - j * p0) / (j + 1);
    p0 = p1, p1 = p2;
  }
  return p1 - p0;
}

}  // namespace

RadauTableau radau_tableau(int s) {
  assert(s >= 1 && s <= 9 && s % 2 == 1);
  RadauTableau t;
  t.s = s;
  t.c.resize(s);
  int found = 0;
  const int grid = 4000;
  for (int g = 0; g < grid && found < s - 1; ++g) {
    double a = double(g) / grid, b = double(g + 1) / grid;
    double fa = radau_poly(s, a);
    if (fa * radau_poly(s, b) > 0.0) continue;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (a + b), fm = radau_poly(s, mid);
      if ((fm < 0) == (fa < 0)) a = mid, fa = fm; else b = mid;
    }
    t.c[found++] = 0.5 * (a + b);
  }
  t.c[s - 1] = 1.0;
  // A = C V^-1 with V_kj = c_j^k and C_ik = c_i^(k+1) / (k+1): int_0^{c_i} of the Lagrange basis.
  Eigen::MatrixXd V(s, s), C(s, s);
  for (int i = 0; i < s; ++i)
    for (int k = 0; k < s; ++k) V(k, i) = std::pow(t.c[i], k), C(i, k) = std::pow(t.c[i], k + 1) / (k + 1);
  t.A = V.partialPivLu().solve(C.transpose()).transpose();  // V A^T = C^T
  t.A2 = t.A * t.A;
  const Eigen::VectorXcd ev = t.A.eigenvalues();
  for (int i = 0; i < s; ++i)
    if (std::abs(ev[i].imag()) < 1e-12) t.gamma0 = ev[i].real();
  // Embedded order-s formula y0 + h (gamma0 f0 + sum b_hat_i F_i): sum b_hat_i c_i^(k-1) = 1/k - gamma0 [k = 1].
  Eigen::VectorXd rhs(s);
  for (int k = 0; k < s; ++k) rhs[k] = 1.0 / (k + 1) - (k == 0 ? t.gamma0 : 0.0);
  const Eigen::VectorXd b_hat = V.partialPivLu().solve(rhs);
  t.e = b_hat - t.A.row(s - 1).transpose();
  return t;
}

}  // namespace slidelink::spectral
