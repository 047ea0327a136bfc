// Element matrices (eqs. 45-49): Gauss quadrature against closed forms and
// against exact polynomial integration (an independent algorithm).
#include <doctest/doctest.h>

#include <array>
#include <cmath>

#include "core/element.hpp"

using namespace slidelink;

namespace {

// Polynomials in x as coefficient arrays (degree <= 7).
using Poly = std::array<double, 8>;
Poly mul(const Poly& a, const Poly& b) {
  Poly c{};
  for (int i = 0; i < 8; ++i)
    for (int j = 0; i + j < 8; ++j) c[i + j] += a[i] * b[j];
  return c;
}
double integrate(const Poly& p, double l) {
  double s = 0, lk = l;
  for (int k = 0; k < 8; ++k, lk *= l) s += p[k] * lk / (k + 1);
  return s;
}
Poly deriv(const Poly& p) {
  Poly d{};
  for (int k = 1; k < 8; ++k) d[k - 1] = k * p[k];
  return d;
}
std::array<Poly, 4> shape_polys(double l) {
  // Hermite cubics in x (not x/l).
  const double l2 = l * l, l3 = l2 * l;
  return {Poly{1, 0, -3 / l2, 2 / l3}, Poly{0, 1, -2 / l, 1 / l2}, Poly{0, 0, 3 / l2, -2 / l3},
          Poly{0, 0, -1 / l, 1 / l2}};
}

double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1e-300, b.norm());
}

}  // namespace

TEST_CASE("element matrices: Gauss quadrature matches exact polynomial integration (rel 1e-13)") {
  const double rho = 4.015, EI = 756.65;
  for (double l : {0.9, 0.1125, 2.0}) {
    const ElementMatrices m = element_matrices(rho, EI, l);
    const auto N = shape_polys(l);
    Mat4 M, K, B, C, ka1, ka2;
    Vec4 a, b, d, e;
    const Poly x{0, 1}, lmx{l, -1}, l2mx2{l * l, 0, -1};
    for (int i = 0; i < 4; ++i) {
      const Poly Ni = N[i], dNi = deriv(Ni), ddNi = deriv(dNi);
      a[i] = rho * integrate(Ni, l);
      b[i] = rho * integrate(dNi, l);
      d[i] = rho * integrate(mul(x, dNi), l);
      e[i] = rho * integrate(mul(x, Ni), l);
      for (int j = 0; j < 4; ++j) {
        const Poly Nj = N[j], dNj = deriv(Nj), ddNj = deriv(dNj);
        M(i, j) = rho * integrate(mul(Ni, Nj), l);
        K(i, j) = EI * integrate(mul(ddNi, ddNj), l);
        B(i, j) = rho * integrate(mul(dNi, dNj), l);
        C(i, j) = rho * integrate(mul(dNi, Nj), l);
        ka1(i, j) = rho * integrate(mul(lmx, mul(dNi, dNj)), l);
        ka2(i, j) = rho * integrate(mul(l2mx2, mul(dNi, dNj)), l);
      }
    }
    CHECK(rel_err(m.M, M) < 1e-13);
    CHECK(rel_err(m.K, K) < 1e-13);
    CHECK(rel_err(m.B, B) < 1e-13);
    CHECK(rel_err(m.C, C) < 1e-13);
    CHECK(rel_err(m.ka1, ka1) < 1e-13);
    CHECK(rel_err(m.ka2, ka2) < 1e-13);
    CHECK(rel_err(m.Bn, B / rho) < 1e-13);
    CHECK(rel_err(m.a, a) < 1e-13);
    CHECK(rel_err(m.b, b) < 1e-13);
    CHECK(rel_err(m.d, d) < 1e-13);
    CHECK(rel_err(m.e, e) < 1e-13);
  }
}

TEST_CASE("element matrices: textbook closed forms (rel 1e-13)") {
  const double rho = 2.5, EI = 100.0, l = 0.7;
  const ElementMatrices m = element_matrices(rho, EI, l);
  CHECK(rel_err(m.M, mass_closed_form(rho, l)) < 1e-13);
  CHECK(rel_err(m.K, stiffness_closed_form(EI, l)) < 1e-13);
  Mat4 B;  // consistent geometric stiffness, rho/(30 l) [...]
  B << 36, 3 * l, -36, 3 * l, 3 * l, 4 * l * l, -3 * l, -l * l, -36, -3 * l, 36, -3 * l, 3 * l,
      -l * l, -3 * l, 4 * l * l;
  CHECK(rel_err(m.B, rho / (30 * l) * B) < 1e-13);
  CHECK(rel_err(m.a, rho * Vec4(l / 2, l * l / 12, l / 2, -l * l / 12)) < 1e-13);
  CHECK(rel_err(m.b, rho * Vec4(-1, 0, 1, 0)) < 1e-13);
  // Symmetry where the integrand is symmetric; C + C^T = [N^T N]_0^l (by parts).
  CHECK((m.M - m.M.transpose()).norm() < 1e-14);
  CHECK((m.ka1 - m.ka1.transpose()).norm() < 1e-14);
  Mat4 ends = Mat4::Zero();
  ends(2, 2) = rho;  // N(l) = [0 0 1 0], N(0) = [1 0 0 0]
  ends(0, 0) = -rho;
  CHECK((m.C + m.C.transpose() - ends).norm() < 1e-12);
}

TEST_CASE("transition stiffness is the outer block of a Hermite element of the free length") {
  const double EI = 756.65;
  for (double eps : {0.9, 0.3, 1e-3}) {
    const Mat4 K = stiffness_closed_form(EI, eps);
    CHECK(rel_err(transition_stiffness(EI, eps), K.bottomRightCorner<2, 2>()) < 1e-14);
  }
}

TEST_CASE("shape functions: partition of unity, nodal values and derivative consistency") {
  const double l = 0.9;
  for (double x : {0.0, 0.1, 0.45, 0.9}) {
    const Vec4 N = hermite_N(x, l);
    CHECK(N[0] + N[2] == doctest::Approx(1.0).epsilon(1e-14));
    // central differences of N and N' against dN and ddN (h^2 error, tol 1e-6)
    const double h = 1e-5;
    const Vec4 fd1 = (hermite_N(x + h, l) - hermite_N(x - h, l)) / (2 * h);
    const Vec4 fd2 = (hermite_dN(x + h, l) - hermite_dN(x - h, l)) / (2 * h);
    CHECK((fd1 - hermite_dN(x, l)).norm() < 1e-6);
    CHECK((fd2 - hermite_ddN(x, l)).norm() < 1e-6);
  }
  CHECK(hermite_N(l, l)[2] == doctest::Approx(1.0));
  CHECK(hermite_dN(0.0, l)[1] == doctest::Approx(1.0));
  CHECK(hermite_dN(l, l)[3] == doctest::Approx(1.0));
}
