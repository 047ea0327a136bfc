#include "core/band.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace slidelink {

namespace {
bool finite(double x) { return std::isfinite(x); }
bool finite(const std::complex<double>& x) { return std::isfinite(x.real()) && std::isfinite(x.imag()); }

inline double inverse(double a) { return 1.0 / a; }
inline std::complex<double> inverse(const std::complex<double>& a) {
  const double d = 1.0 / (a.real() * a.real() + a.imag() * a.imag());
  return {a.real() * d, -a.imag() * d};
}
}  // namespace

template <class T>
void Band<T>::reset(int n) {
  assert(n <= cap_);
  n_ = n;
  std::fill(data_.begin(), data_.begin() + static_cast<long>(n) * width, T(0));
}

template <class T>
void Band<T>::add_block(int r0, const Eigen::Matrix4d& A, double s) {
  if (r0 >= 0 && r0 + 4 <= n_) {  // interior: no clipping
    for (int a = 0; a < 4; ++a) {
      T* row = &(*this)(r0 + a, r0);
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

template <class T>
void Band<T>::multiply(const T* x, T* y) const {
  auto edge = [&](int i) {
    const int j0 = std::max(0, i - p), j1 = std::min(n_ - 1, i + p);
    T acc(0);
    for (int j = j0; j <= j1; ++j) acc += band_mul((*this)(i, j), x[j]);
    y[i] = acc;
  };
  const int i0 = std::min(p, n_), i1 = std::max(i0, n_ - p);
  for (int i = 0; i < i0; ++i) edge(i);
  for (int i = i0; i < i1; ++i) {  // full rows: fixed width, unrolled by the compiler
    const T* a = &data_[static_cast<size_t>(i) * width];
    const T* xi = x + (i - p);
    T acc(0);
    for (int k = 0; k < width; ++k) acc += band_mul(a[k], xi[k]);
    y[i] = acc;
  }
  for (int i = i1; i < n_; ++i) edge(i);
}

template <class T>
bool Band<T>::factor() {
  for (int k = 0; k < n_; ++k) {
    T* rk = &data_[static_cast<size_t>(k) * width];  // row k: entry (k, j) at rk[j - k + p]
    const T piv = rk[p];
    if (!finite(piv) || piv == T(0)) return false;
    const T inv = inverse(piv);
    if (!finite(inv)) return false;
    rk[p] = inv;  // the diagonal keeps 1 / pivot: solve() multiplies
    const int i1 = std::min(n_ - 1, k + p);
    for (int i = k + 1; i <= i1; ++i) {
      T* ri = &data_[static_cast<size_t>(i) * width];  // entry (i, j) at ri[j - i + p]
      const T f = band_mul(ri[k - i + p], inv);
      ri[k - i + p] = f;
      for (int j = k + 1; j <= i1; ++j) ri[j - i + p] -= band_mul(f, rk[j - k + p]);
    }
  }
  return true;
}

template <class T>
void Band<T>::solve(T* x) const {
  for (int i = 0; i < n_; ++i) forward_row(i, x);
  for (int i = n_ - 1; i >= 0; --i) backward_row(i, x);
}

template <class T>
void Band<T>::assign_tail(const Band& src, int shift) {
  reset(src.n_ - shift);
  std::copy(src.data_.begin() + static_cast<long>(shift) * width,
            src.data_.begin() + static_cast<long>(src.n_) * width, data_.begin());
  // Entries that pointed into the dropped columns.
  for (int i = 0; i < std::min(n_, p); ++i)
    for (int j = i - p; j < 0; ++j) (*this)(i, j) = T(0);
}

template <class T>
Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> Band<T>::dense() const {
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> D = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>::Zero(n_, n_);
  for (int i = 0; i < n_; ++i)
    for (int j = std::max(0, i - p); j <= std::min(n_ - 1, i + p); ++j) D(i, j) = (*this)(i, j);
  return D;
}

template class Band<double>;
template class Band<std::complex<double>>;

void solve_together(const Band<double>& E, double* x, const Band<std::complex<double>>* C,
                    std::complex<double>* const* y, int nc) {
  assert(nc >= 0 && nc <= 2);
  const int n = E.size();
  if (nc == 2) {
    for (int i = 0; i < n; ++i) E.forward_row(i, x), C[0].forward_row(i, y[0]), C[1].forward_row(i, y[1]);
    for (int i = n - 1; i >= 0; --i) E.backward_row(i, x), C[0].backward_row(i, y[0]), C[1].backward_row(i, y[1]);
  } else if (nc == 1) {
    for (int i = 0; i < n; ++i) E.forward_row(i, x), C[0].forward_row(i, y[0]);
    for (int i = n - 1; i >= 0; --i) E.backward_row(i, x), C[0].backward_row(i, y[0]);
  } else {
    E.solve(x);
  }
}

namespace {
template <bool with_C>
void subtract_rows(const Band<double>& A, const double* x, const Band<double>& B, const double* y,
                   const Band<double>* C, const double* z, const double* f, double* r) {
  constexpr int p = Band<double>::p, w = Band<double>::width;
  const int n = A.size();
  auto edge = [&](int i) {
    double acc = f[i];
    for (int j = std::max(0, i - p); j <= std::min(n - 1, i + p); ++j) {
      acc -= A(i, j) * x[j] + B(i, j) * y[j];
      if constexpr (with_C) acc -= (*C)(i, j) * z[j];
    }
    r[i] = acc;
  };
  const int i0 = std::min(p, n), i1 = std::max(i0, n - p);
  for (int i = 0; i < i0; ++i) edge(i);
  for (int i = i0; i < i1; ++i) {
    const double *a = A.row(i), *b = B.row(i), *xi = x + (i - p), *yi = y + (i - p);
    double acc = 0.0;
    for (int k = 0; k < w; ++k) acc += a[k] * xi[k] + b[k] * yi[k];
    if constexpr (with_C) {
      const double *c = C->row(i), *zi = z + (i - p);
      for (int k = 0; k < w; ++k) acc += c[k] * zi[k];
    }
    r[i] = f[i] - acc;
  }
  for (int i = i1; i < n; ++i) edge(i);
}
}  // namespace

void subtract_products(const Band<double>& A, const double* x, const Band<double>& B, const double* y,
                       const Band<double>* C, const double* z, const double* f, double* r) {
  assert(B.size() == A.size() && (!C || C->size() == A.size()));
  if (C) subtract_rows<true>(A, x, B, y, C, z, f, r);
  else subtract_rows<false>(A, x, B, y, nullptr, z, f, r);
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
