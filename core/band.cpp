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

}  // namespace slidelink
