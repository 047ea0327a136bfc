#pragma once
// Radau IIA's dense output: the polynomial in theta = (t - t0) / h of degree
// S + 4 through q, v at both ends of the last accepted step, a at its start
// and the stage accelerations (a at the end among them): local error
// O(h^(S+3)), which keeps the interpolant below the order-(2S-1) step error
// at tight tolerances where a quintic Hermite (O(h^6)) would not.
#include <Eigen/Dense>
#include <cmath>

#include "core/radau_tableau.hpp"

namespace slidelink::radau {

template <int S>
class DenseOutput {
 public:
  static constexpr int nd = S + 5;  // conditions = coefficients

  DenseOutput(const Tableau<S>& tb, int capacity)
      : q_start_(Eigen::VectorXd::Zero(capacity)), v_start_(q_start_), a_start_(q_start_) {
    // Row r of B is the condition r on the monomials theta^k.
    Eigen::Matrix<double, nd, nd> B = Eigen::Matrix<double, nd, nd>::Zero();
    for (int k = 0; k < nd; ++k) {
      B(0, k) = k == 0;                                 // q(0)
      B(1, k) = k == 1;                                 // q'(0) = h v0
      B(2, k) = k == 2 ? 2.0 : 0.0;                     // q''(0) = h^2 a0
      B(3, k) = 1.0;                                    // q(1)
      B(4, k) = k;                                      // q'(1) = h v1
      for (int j = 0; j < S; ++j)                       // q''(c_j) = h^2 A_j
        B(5 + j, k) = k >= 2 ? k * (k - 1) * std::pow(tb.c[j], k - 2) : 0.0;
    }
    const Eigen::Matrix<double, nd, nd> P = B.fullPivLu().inverse();
    for (int k = 0; k < nd; ++k)
      for (int r = 0; r < nd; ++r) basis_[k][r] = P(k, r);
  }

  // The start of the step being accepted: q, v, a there (N each).
  void keep_start(const double* q, const double* v, const double* a, int N) {
    for (int i = 0; i < N; ++i) q_start_[i] = q[i], v_start_[i] = v[i], a_start_[i] = a[i];
  }
  // N: the acceleration at the last accepted step's start [m/s^2 ...].
  const double* a_start() const { return a_start_.data(); }

  // q, v (N each) at theta in the last accepted step of size h, which ended
  // at (q1, v1) with the stage accelerations A (S N, interleaved).
  void evaluate(double th, double h, const double* q1, const double* v1, const double* A, int N, double* q,
                double* v) const {
    double phi[nd], dphi[nd];  // basis values and d/dtheta
    for (int m = 0; m < nd; ++m) {
      double b = 0.0, d = 0.0;
      for (int k = nd - 1; k >= 0; --k) b = b * th + basis_[k][m];
      for (int k = nd - 1; k >= 1; --k) d = d * th + k * basis_[k][m];
      phi[m] = b, dphi[m] = d;
    }
    const double h2 = h * h;
    const Eigen::VectorXd &qa = q_start_, &va = v_start_, &aa = a_start_;
    for (int i = 0; i < N; ++i) {
      const double* Ai = &A[S * i];
      double x = phi[0] * qa[i] + phi[1] * h * va[i] + phi[2] * h2 * aa[i] + phi[3] * q1[i] + phi[4] * h * v1[i];
      double dx = dphi[0] * qa[i] + dphi[1] * h * va[i] + dphi[2] * h2 * aa[i] + dphi[3] * q1[i] +
                  dphi[4] * h * v1[i];
      for (int j = 0; j < S; ++j) x += phi[5 + j] * h2 * Ai[j], dx += dphi[5 + j] * h2 * Ai[j];
      q[i] = x;
      v[i] = h > 0.0 ? dx / h : v1[i];
    }
  }

  // The accelerations (N) at theta: the polynomial's second derivative, which
  // interpolates the step's own stage accelerations (a at the start and at
  // each c_j), so it never differentiates K q of the dense state (issue 29:
  // between step ends that state's stiff modes are off the slow solution).
  void evaluate_acceleration(double th, double h, const double* q1, const double* v1, const double* A, int N,
                             double* a) const {
    double d2[nd];  // d^2/dtheta^2 of the basis functions
    for (int m = 0; m < nd; ++m) {
      double d = 0.0;
      for (int k = nd - 1; k >= 2; --k) d = d * th + k * (k - 1) * basis_[k][m];
      d2[m] = d;
    }
    const double ih2 = h > 0.0 ? 1.0 / (h * h) : 0.0;
    for (int i = 0; i < N; ++i) {
      const double* Ai = &A[S * i];
      if (h <= 0.0) {
        a[i] = Ai[S - 1];
        continue;
      }
      double x = (d2[0] * q_start_[i] + d2[3] * q1[i]) * ih2 + (d2[1] * v_start_[i] + d2[4] * v1[i]) / h +
                 d2[2] * a_start_[i];
      for (int j = 0; j < S; ++j) x += d2[5 + j] * Ai[j];
      a[i] = x;
    }
  }

 private:
  double basis_[nd][nd];  // coefficient of theta^k in the basis function of condition r: [k][r]
  Eigen::VectorXd q_start_, v_start_, a_start_;  // N: the last accepted step's start [m, m/s, m/s^2 ...]
};

}  // namespace slidelink::radau
