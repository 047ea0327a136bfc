#include "core/element.hpp"

#include <array>
#include <cassert>
#include <cmath>

namespace slidelink {

namespace {
struct Rule {
  std::array<double, 8> x{}, w{};  // nodes and weights on [-1, 1]
};

Rule gauss_legendre(int n) {
  // Newton on Legendre polynomials: accurate to round-off for n <= 8.
  Rule r;
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) p1 = z, p0 = 1.0;
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    r.x[i] = z;
    r.w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
  return r;
}
}  // namespace

QuadratureRule gauss_legendre_unit(int n) {
  assert(n >= 1 && n <= 8);
  const Rule r = gauss_legendre(n);
  QuadratureRule q;
  q.n = n;
  for (int i = 0; i < n; ++i) q.x[i] = 0.5 * (r.x[i] + 1.0), q.w[i] = 0.5 * r.w[i];
  return q;
}

ElementMatrices element_matrices(double rho, double EI, double l, int points) {
  assert(points >= 1 && points <= 8 && l > 0.0);
  const Rule r = gauss_legendre(points);
  ElementMatrices m;
  m.l = l;
  for (Mat4* p : {&m.M, &m.K, &m.B, &m.C, &m.ka1, &m.ka2}) p->setZero();
  for (Vec4* p : {&m.a, &m.b, &m.d, &m.e}) p->setZero();
  for (int g = 0; g < points; ++g) {
    const double x = 0.5 * l * (r.x[g] + 1.0), w = 0.5 * l * r.w[g];
    const Vec4 N = hermite_N(x, l), dN = hermite_dN(x, l), ddN = hermite_ddN(x, l);
    const Mat4 dNdN = dN * dN.transpose();
    m.M += w * rho * N * N.transpose();
    m.K += w * EI * ddN * ddN.transpose();
    m.B += w * rho * dNdN;
    m.C += w * rho * dN * N.transpose();
    m.ka1 += w * rho * (l - x) * dNdN;
    m.ka2 += w * rho * (l * l - x * x) * dNdN;
    m.a += w * rho * N;
    m.b += w * rho * dN;
    m.d += w * rho * x * dN;
    m.e += w * rho * x * N;
  }
  m.Bn = m.B / rho;
  return m;
}

Mat4 mass_closed_form(double rho, double l) {
  Mat4 M;
  M << 156, 22 * l, 54, -13 * l,  //
      22 * l, 4 * l * l, 13 * l, -3 * l * l,  //
      54, 13 * l, 156, -22 * l,  //
      -13 * l, -3 * l * l, -22 * l, 4 * l * l;
  return rho * l / 420.0 * M;
}

Mat4 stiffness_closed_form(double EI, double l) {
  Mat4 K;
  K << 12, 6 * l, -12, 6 * l,  //
      6 * l, 4 * l * l, -6 * l, 2 * l * l,  //
      -12, -6 * l, 12, -6 * l,  //
      6 * l, 2 * l * l, -6 * l, 4 * l * l;
  return EI / (l * l * l) * K;
}

Mat2 transition_stiffness(double EI, double eps) {
  Mat2 K;
  K << 12.0, -6.0 * eps, -6.0 * eps, 4.0 * eps * eps;
  return EI / (eps * eps * eps) * K;
}

Mat2 transition_stiffness_rate(double EI, double eps) {
  Mat2 K;  // d/deps of [12/eps^3, -6/eps^2; -6/eps^2, 4/eps]
  K << -36.0 / eps, 12.0, 12.0, -4.0 * eps;
  return EI / (eps * eps * eps) * K;
}

}  // namespace slidelink
