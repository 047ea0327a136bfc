#pragma once
// Banded matrices of half-bandwidth 3 (Hermite beam elements couple a node
// with its neighbours only) and an in-place LU factorisation without
// pivoting: the matrices factored here (mass, effective Newmark-type
// matrices, bending stiffness) have a positive definite symmetric part, so
// every leading minor is nonsingular. O(N) storage and work.

#include <complex>
#include <vector>

#include <Eigen/Core>

namespace slidelink {

// Complex products written out: std::complex's operator* guards against
// inf and NaN with a branch per product (and operator/ with a libgcc call)
// that the solves here never need, since factor() rejects a pivot that is
// not finite (docs/performance-notes.md).
inline std::complex<double> cmul(const std::complex<double>& a, const std::complex<double>& b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}
inline double band_mul(double a, double b) { return a * b; }
inline std::complex<double> band_mul(const std::complex<double>& a, const std::complex<double>& b) { return cmul(a, b); }
inline double real_of_product(const std::complex<double>& a, const std::complex<double>& b) {
  return a.real() * b.real() - a.imag() * b.imag();
}

// T = double, or std::complex<double> for the complex blocks of a
// transformed Runge-Kutta stage system (mu^2 M + mu D + K with Im mu > 0:
// its imaginary part is positive definite, so no pivoting is needed either).
template <class T>
class Band {
 public:
  static constexpr int p = 3;           // half-bandwidth
  static constexpr int width = 2 * p + 1;

  Band() = default;
  explicit Band(int capacity) { reserve(capacity); }

  void reserve(int capacity) { data_.assign(static_cast<size_t>(capacity) * width, T(0)); cap_ = capacity; }
  // Sets the size (<= capacity) and zeroes the entries; no allocation.
  void reset(int n);
  int size() const { return n_; }

  T& operator()(int i, int j) { return data_[static_cast<size_t>(i) * width + (j - i + p)]; }
  T operator()(int i, int j) const { return data_[static_cast<size_t>(i) * width + (j - i + p)]; }
  // Row i's band: entry (i, i - p + k) at k = 0 .. 2p (entries outside [0, n) are zero).
  const T* row(int i) const { return &data_[static_cast<size_t>(i) * width]; }

  // Adds s * A (4x4 block) at rows/cols [r0, r0+4), clipped to [0, n): a
  // transition element starts at r0 = -2 and keeps only its outer node.
  void add_block(int r0, const Eigen::Matrix4d& A, double s = 1.0);

  // y = A x (x, y of size n).
  void multiply(const T* x, T* y) const;

  // In place (L below, U above the diagonal, which holds 1 / pivot); returns
  // false if a pivot is not finite or vanishes.
  bool factor();
  // x <- A^{-1} x after factor().
  void solve(T* x) const;
  // solve() one row at a time: forward_row for i = 0 .. n-1, then
  // backward_row for i = n-1 .. 0 (solve_together interleaves systems).
  void forward_row(int i, T* x) const {
    const T* a = row(i);
    if (i >= p) {
      x[i] -= band_mul(a[0], x[i - 3]) + band_mul(a[1], x[i - 2]) + band_mul(a[2], x[i - 1]);
    } else {
      for (int j = 0; j < i; ++j) x[i] -= band_mul(a[j - i + p], x[j]);
    }
  }
  void backward_row(int i, T* x) const {
    const T* a = row(i);
    if (i + p < n_) {
      x[i] = band_mul(x[i] - (band_mul(a[4], x[i + 1]) + band_mul(a[5], x[i + 2]) + band_mul(a[6], x[i + 3])), a[3]);
    } else {
      for (int j = i + 1; j < n_; ++j) x[i] -= band_mul(a[j - i + p], x[j]);
      x[i] = band_mul(x[i], a[p]);
    }
  }
  static_assert(p == 3, "forward_row and backward_row write the full rows out for half-bandwidth 3");

  // This <- src without its first `shift` rows and columns (no allocation).
  void assign_tail(const Band& src, int shift);

  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> dense() const;  // tests and diagnostics only

 private:
  std::vector<T> data_;  // row-major bands, n x width
  int n_ = 0, cap_ = 0;
};

using BandMatrix = Band<double>;
using ComplexBandMatrix = Band<std::complex<double>>;
extern template class Band<double>;
extern template class Band<std::complex<double>>;

// Solves E x = x and C[k] y[k] = y[k] (k < nc <= 2) after factor(), row by
// row together: the recurrences are independent, so interleaving them
// hides each one's latency (radau's real and complex blocks).
void solve_together(const Band<double>& E, double* x, const Band<std::complex<double>>* C,
                    std::complex<double>* const* y, int nc);

// r = f - A x - B y - C z (C optional: nullptr), in one pass over the rows:
// radau's stage residual, three products per stage per sweep. r must not
// alias x, y or z. All of size A.size().
void subtract_products(const Band<double>& A, const double* x, const Band<double>& B, const double* y,
                       const Band<double>* C, const double* z, const double* f, double* r);

// General banded matrix (kl sub-, ku super-diagonals, set at reserve) with
// LU and partial pivoting, LAPACK dgbtrf layout: the coupled stage systems
// of implicit Runge-Kutta methods are banded but not definite, so they
// need row exchanges; pivoting widens U to kl + ku. O(N kl (kl + ku)).
class PivotedBandMatrix {
 public:
  PivotedBandMatrix() = default;
  PivotedBandMatrix(int capacity, int kl, int ku) { reserve(capacity, kl, ku); }

  void reserve(int capacity, int kl, int ku);
  // Sets the size (<= capacity) and zeroes the entries; no allocation.
  void reset(int n);
  int size() const { return n_; }
  int kl() const { return kl_; }
  int ku() const { return ku_; }

  // Entry (i, j): i - j in [-ku, kl] when filling; U reaches j - i = kl + ku after factor().
  double& operator()(int i, int j) { return ab_[static_cast<size_t>(kl_ + ku_ + i - j) + static_cast<size_t>(j) * ld_]; }
  double operator()(int i, int j) const { return ab_[static_cast<size_t>(kl_ + ku_ + i - j) + static_cast<size_t>(j) * ld_]; }

  // In place; returns false on a zero or non-finite pivot.
  bool factor();
  // x <- A^{-1} x after factor().
  void solve(double* x) const;

  Eigen::MatrixXd dense() const;  // before factor(); tests only

 private:
  std::vector<double> ab_;  // column-major band, ld_ x capacity
  std::vector<int> piv_;    // row exchanged with row j at step j
  int n_ = 0, cap_ = 0, kl_ = 0, ku_ = 0, ld_ = 1;
};

}  // namespace slidelink
