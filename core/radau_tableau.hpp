#pragma once
// Radau IIA tableaus for any number of stages, with what the integrator
// needs besides c and a: the eigen-decomposition of a (the transformed
// Newton blocks) and RADAU5's error-estimate weights.

#include <cmath>
#include <complex>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "core/band.hpp"

namespace slidelink {

// Radau IIA with S stages: the tableau, its eigen-decomposition and the
// error-estimate weights, computed once from the definitions (long double
// where it is cheap).
template <int S>
struct Tableau {
  static constexpr int blocks = (S + 1) / 2;  // transformed blocks: one real eigenvalue, then one per conjugate pair
  double c[S];
  double a[S][S];   // Radau matrix
  double a2[S][S];  // a^2
  double u1;        // the real eigenvalue of a^-1 (RADAU5's u1 = 1 / gamma0)
  double dd[S];     // RADAU5's error weights on the stage increments Z_i
  std::complex<double> lam[blocks];      // eigenvalues of a: [0] real, then one of each pair (Im < 0, so Im mu > 0)
  std::complex<double> V[S][blocks];     // the matching eigenvectors (column 0 real)
  std::complex<double> Vi[blocks][S];    // the matching rows of V^-1 (row 0 real)

  // Stage s's sums over the stage accelerations A[0..S): dq = (a^2 A)_s, dv = (a A)_s.
  void stage_sums(int s, const double* A, double& dq, double& dv) const {
    dq = 0.0, dv = 0.0;
    for (int j = 0; j < S; ++j) dq += a2[s][j] * A[j], dv += a[s][j] * A[j];
  }
  // Into the transformed blocks, one DOF: w = (V^-1 r)_0, wc[k] = (V^-1 r)_k
  // (k >= 1), with r_s at r[s * stride].
  void to_blocks(const double* r, int stride, double& w, std::complex<double>* wc) const {
    w = 0.0;
    for (int s = 0; s < S; ++s) w += Vi[0][s].real() * r[s * stride];
    for (int k = 1; k < blocks; ++k) {
      std::complex<double> c = 0.0;
      for (int s = 0; s < S; ++s) c += Vi[k][s] * r[s * stride];
      wc[k] = c;
    }
  }
  // Back from the blocks, one DOF: d_s = (V x)_s for the real block's x and
  // the complex blocks' xc[k] (k >= 1; their conjugates give the factor 2).
  void from_blocks(double x, const std::complex<double>* xc, double* d) const {
    for (int s = 0; s < S; ++s) {
      double v = V[s][0].real() * x;
      for (int k = 1; k < blocks; ++k) v += 2.0 * real_of_product(V[s][k], xc[k]);
      d[s] = v;
    }
  }

  Tableau() {
    using LD = long double;
    using MatL = Eigen::Matrix<LD, S, S>;
    using VecL = Eigen::Matrix<LD, S, 1>;
    // Nodes: zeros of P_S(2x - 1) - P_{S-1}(2x - 1) on (0, 1], by bisection.
    auto f = [](LD x) {
      LD p0 = 1, p1 = 2 * x - 1;
      for (int k = 1; k < S; ++k) {
        const LD p2 = ((2 * k + 1) * (2 * x - 1) * p1 - k * p0) / (k + 1);
        p0 = p1, p1 = p2;
      }
      return p1 - p0;
    };
    // Each f value computed once, and the bisection stopped where it stops
    // moving: the same nodes as evaluating f afresh for 200 halvings, at a
    // fraction of the start-up time (docs/performance-notes.md).
    int found = 0;
    constexpr int grid = 4000;
    LD f_next = f(LD(0) / grid);
    for (int g = 0; g < grid && found < S - 1; ++g) {
      LD lo = LD(g) / grid, hi = LD(g + 1) / grid;
      LD f_lo = f_next;
      f_next = f(hi);
      if (f_lo * f_next > 0) continue;
      for (int it = 0; it < 200; ++it) {
        const LD mid = (lo + hi) / 2, f_mid = f(mid);
        const bool left = f_lo * f_mid <= 0;
        LD& side = left ? hi : lo;
        if (side == mid) break;  // a fixed point: every later halving is this one
        side = mid;
        if (!left) f_lo = f_mid;
      }
      c[found++] = static_cast<double>((lo + hi) / 2);
    }
    c[S - 1] = 1.0;
    // a_ij = int_0^{c_i} l_j: sum_j a_ij c_j^k = c_i^{k+1} / (k + 1).
    MatL Vd;
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < S; ++j) Vd(k, j) = std::pow(LD(c[j]), k);
    const auto lu = Vd.fullPivLu();
    MatL A;
    for (int i = 0; i < S; ++i) {
      VecL r;
      for (int k = 0; k < S; ++k) r(k) = std::pow(LD(c[i]), k + 1) / (k + 1);
      A.row(i) = lu.solve(r).transpose();
    }
    const MatL A2 = A * A;
    for (int i = 0; i < S; ++i)
      for (int j = 0; j < S; ++j) a[i][j] = static_cast<double>(A(i, j)), a2[i][j] = static_cast<double>(A2(i, j));

    // a = V diag(lambda) V^-1.
    const Eigen::Matrix<double, S, S> Ad = A.template cast<double>();
    Eigen::EigenSolver<Eigen::Matrix<double, S, S>> es(Ad);
    Eigen::Matrix<std::complex<double>, S, S> Vf = es.eigenvectors();
    const auto ev = es.eigenvalues();
    int real_k = -1;
    for (int k = 0; k < S; ++k)
      if (std::abs(ev(k).imag()) < 1e-12) real_k = k;
    int big = 0;  // make the real eigenvector real
    for (int r = 1; r < S; ++r)
      if (std::abs(Vf(r, real_k)) > std::abs(Vf(big, real_k))) big = r;
    Vf.col(real_k) /= Vf(big, real_k) / std::abs(Vf(big, real_k));
    const Eigen::Matrix<std::complex<double>, S, S> Vinv = Vf.inverse();
    int sel[blocks], n = 0;
    sel[n++] = real_k;
    for (int k = 0; k < S; ++k)
      if (ev(k).imag() < -1e-12) sel[n++] = k;
    for (int k = 0; k < blocks; ++k) {
      lam[k] = ev(sel[k]);
      for (int s = 0; s < S; ++s) V[s][k] = Vf(s, sel[k]), Vi[k][s] = Vinv(sel[k], s);
    }
    lam[0] = lam[0].real();
    u1 = 1.0 / lam[0].real();

    // Embedded method of order S with b0 = gamma0 = 1 / u1 on f(t0, y0):
    // sum_i bh_i c_i^k = 1 / (k + 1) - gamma0 [k = 0]; err weights
    // e = (bh - b)^T a^-1, dd = e / gamma0.
    const LD g0 = LD(1) / LD(u1);
    VecL r;
    for (int k = 0; k < S; ++k) r(k) = LD(1) / (k + 1) - (k == 0 ? g0 : LD(0));
    const VecL bh = lu.solve(r);
    const VecL e = A.transpose().fullPivLu().solve(bh - A.row(S - 1).transpose());
    for (int i = 0; i < S; ++i) dd[i] = static_cast<double>(e(i) / g0);
  }
};

}  // namespace slidelink
