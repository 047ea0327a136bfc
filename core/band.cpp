#include "core/band.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace slidelink {

void BandMatrix::reset(int n) {
  assert(n <= cap_);
  n_ = n;
  std::fill(data_.begin(), data_.begin() + static_cast<long>(n) * width, 0.0);
}

void BandMatrix::add_block(int r0, const Eigen::Matrix4d& A, double s) {
  if (r0 >= 0 && r0 + 4 <= n_) {  // interior: no clipping
    for (int a = 0; a < 4; ++a) {
      double* row = &(*this)(r0 + a, r0);
      for (int b = 0; b < 4; ++b) row[b] += s * A(a, b);
    }
    return;
  }
  for (int a = 0; a < 4; ++a) {
    const int i = r0 + a;
    if (i < 0 || i >= n_) continue;
    for (int b = 0; b < 4; ++b) {
      const int j = r0 + b;
      if (j < 0 || j >= n_) continue;
      (*this)(i, j) += s * A(a, b);
    }
  }
}

void BandMatrix::multiply(const double* x, double* y) const {
  for (int i = 0; i < n_; ++i) {
    const int j0 = std::max(0, i - p), j1 = std::min(n_ - 1, i + p);
    double acc = 0.0;
    for (int j = j0; j <= j1; ++j) acc += (*this)(i, j) * x[j];
    y[i] = acc;
  }
}

bool BandMatrix::factor() {
  for (int k = 0; k < n_; ++k) {
    const double piv = (*this)(k, k);
    if (!std::isfinite(piv) || piv == 0.0) return false;
    const int i1 = std::min(n_ - 1, k + p);
    for (int i = k + 1; i <= i1; ++i) {
      const double f = (*this)(i, k) / piv;
      (*this)(i, k) = f;
      for (int j = k + 1; j <= i1; ++j) (*this)(i, j) -= f * (*this)(k, j);
    }
  }
  return true;
}

void BandMatrix::solve(double* x) const {
  for (int i = 0; i < n_; ++i) {
    const int j0 = std::max(0, i - p);
    for (int j = j0; j < i; ++j) x[i] -= (*this)(i, j) * x[j];
  }
  for (int i = n_ - 1; i >= 0; --i) {
    const int j1 = std::min(n_ - 1, i + p);
    for (int j = i + 1; j <= j1; ++j) x[i] -= (*this)(i, j) * x[j];
    x[i] /= (*this)(i, i);
  }
}

void BandMatrix::assign_tail(const BandMatrix& src, int shift) {
  reset(src.n_ - shift);
  std::copy(src.data_.begin() + static_cast<long>(shift) * width,
            src.data_.begin() + static_cast<long>(src.n_) * width, data_.begin());
  // Entries that pointed into the dropped columns.
  for (int i = 0; i < std::min(n_, p); ++i)
    for (int j = i - p; j < 0; ++j) (*this)(i, j) = 0.0;
}

Eigen::MatrixXd BandMatrix::dense() const {
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n_, n_);
  for (int i = 0; i < n_; ++i)
    for (int j = std::max(0, i - p); j <= std::min(n_ - 1, i + p); ++j) D(i, j) = (*this)(i, j);
  return D;
}

void PivotedBandMatrix::reserve(int capacity, int kl, int ku) {
  kl_ = kl, ku_ = ku, ld_ = 2 * kl + ku + 1, cap_ = capacity;
  ab_.assign(static_cast<size_t>(ld_) * static_cast<size_t>(capacity), 0.0);
  piv_.assign(static_cast<size_t>(capacity), 0);
}

void PivotedBandMatrix::reset(int n) {
  assert(n <= cap_);
  n_ = n;
  std::fill(ab_.begin(), ab_.begin() + static_cast<long>(n) * ld_, 0.0);
}

bool PivotedBandMatrix::factor() {
  // dgbtf2: column by column; ju is the last column the pivots so far reach.
  auto& A = *this;
  int ju = 0;
  for (int j = 0; j < n_; ++j) {
    const int km = std::min(kl_, n_ - 1 - j);
    int jp = 0;
    double big = std::abs(A(j, j));
    for (int i = 1; i <= km; ++i)
      if (std::abs(A(j + i, j)) > big) big = std::abs(A(j + i, j)), jp = i;
    piv_[static_cast<size_t>(j)] = j + jp;
    if (!std::isfinite(big) || big == 0.0) return false;
    ju = std::max(ju, std::min(j + ku_ + jp, n_ - 1));
    if (jp != 0)
      for (int c = j; c <= ju; ++c) std::swap(A(j, c), A(j + jp, c));
    const double inv = 1.0 / A(j, j);
    for (int i = 1; i <= km; ++i) A(j + i, j) *= inv;
    for (int c = j + 1; c <= ju; ++c) {
      const double u = A(j, c);
      if (u == 0.0) continue;
      for (int i = 1; i <= km; ++i) A(j + i, c) -= A(j + i, j) * u;
    }
  }
  return true;
}

void PivotedBandMatrix::solve(double* x) const {
  const auto& A = *this;
  for (int j = 0; j + 1 < n_; ++j) {
    const int l = piv_[static_cast<size_t>(j)];
    if (l != j) std::swap(x[l], x[j]);
    const int lm = std::min(kl_, n_ - 1 - j);
    for (int i = 1; i <= lm; ++i) x[j + i] -= A(j + i, j) * x[j];
  }
  for (int j = n_ - 1; j >= 0; --j) {
    x[j] /= A(j, j);
    const double xj = x[j];
    for (int i = std::max(0, j - kl_ - ku_); i < j; ++i) x[i] -= A(i, j) * xj;
  }
}

Eigen::MatrixXd PivotedBandMatrix::dense() const {
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n_, n_);
  for (int i = 0; i < n_; ++i)
    for (int j = std::max(0, i - kl_); j <= std::min(n_ - 1, i + ku_); ++j) D(i, j) = (*this)(i, j);
  return D;
}

}  // namespace slidelink
