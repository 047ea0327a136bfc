#include "core/spectral/basis.hpp"

#include <cassert>
#include <cmath>

namespace slidelink::spectral {

namespace {

// P_0 .. P_{count-1} at x by the three-term recurrence.
void legendre(double x, int count, std::vector<double>& P) {
  P.assign(static_cast<size_t>(count), 0.0);
  P[0] = 1.0;
  if (count > 1) P[1] = x;
  for (int j = 1; j + 1 < count; ++j) P[j + 1] = ((2 * j + 1) * x * P[j] - j * P[j - 1]) / (j + 1);
}

}  // namespace

Quadrature gauss_legendre(int n) {
  assert(n >= 1);
  Quadrature q;
  q.x.resize(static_cast<size_t>(n));
  q.w.resize(static_cast<size_t>(n));
  std::vector<double> P;
  for (int i = 0; i < n; ++i) {
    // Newton on P_n from the Chebyshev-like guess; converges in a few sweeps.
    double x = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dP = 0.0;
    for (int it = 0; it < 100; ++it) {
      legendre(x, n + 1, P);
      dP = n * (x * P[n] - P[n - 1]) / (x * x - 1.0);
      const double dx = P[n] / dP;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    legendre(x, n + 1, P);
    dP = n * (x * P[n] - P[n - 1]) / (x * x - 1.0);
    // Map [-1, 1] -> [0, 1], ascending.
    const size_t k = static_cast<size_t>(n - 1 - i);
    q.x[k] = 0.5 * (x + 1.0);
    q.w[k] = 1.0 / ((1.0 - x * x) * dP * dP);  // 2 / ((1-x^2) P'^2), halved by the map
  }
  return q;
}

BasisValues basis_at(int P, double eta) {
  const double x = 2.0 * eta - 1.0;
  std::vector<double> L;
  legendre(x, P + 3, L);
  BasisValues b;
  b.phi.resize(P);
  b.d1.resize(P);
  b.d2.resize(P);
  for (int k = 0; k < P; ++k) {
    const double c = std::sqrt(2.0 * k + 1.0);
    b.d2[k] = c * L[k];
    // int_{-1}^x P_k = (P_{k+1} - P_{k-1}) / (2k + 1); d eta = dx / 2.
    b.d1[k] = k == 0 ? c * eta : 0.5 * c * (L[k + 1] - L[k - 1]) / (2 * k + 1);
    if (k == 0) {
      b.phi[k] = 0.5 * c * eta * eta;
    } else {
      const double up = (L[k + 2] - L[k]) / (2 * k + 3);                    // int P_{k+1}
      const double down = k == 1 ? x + 1.0 : (L[k] - L[k - 2]) / (2 * k - 1);  // int P_{k-1}
      b.phi[k] = 0.25 * c * (up - down) / (2 * k + 1);
    }
  }
  return b;
}

BasisIntegrals basis_integrals(int P) {
  BasisIntegrals I;
  I.P = P;
  I.M0 = I.G = I.H = I.B0 = I.B1 = I.B2 = Eigen::MatrixXd::Zero(P, P);
  I.p = I.r = Eigen::VectorXd::Zero(P);
  const Quadrature q = gauss_legendre(P + 4);
  for (size_t g = 0; g < q.x.size(); ++g) {
    const double e = q.x[g], w = q.w[g], u = 1.0 - e;
    const BasisValues b = basis_at(P, e);
    I.M0 += w * b.phi * b.phi.transpose();
    I.G += (w * u) * b.phi * b.d1.transpose();
    I.H += (w * u * u) * b.d1 * b.d1.transpose();
    I.B0 += w * b.d1 * b.d1.transpose();
    I.B1 += (w * u) * b.d1 * b.d1.transpose();
    I.B2 += (w * (1.0 - e * e)) * b.d1 * b.d1.transpose();
    I.p += w * b.phi;
    I.r += (w * e) * b.phi;
  }
  const BasisValues end = basis_at(P, 1.0), start = basis_at(P, 0.0);
  I.tip = end.phi;
  I.tip_slope = end.d1;
  I.exit_curv = start.d2;
  return I;
}

}  // namespace slidelink::spectral
