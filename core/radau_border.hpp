#pragma once
// Radau IIA with free joints: the transformed stage blocks of the coupled
// equations. Each block is mu^2 M_c + mu D_c + K_c on the integrated
// coordinates [q_e; p_F], with M_c = [M, -C; -C^T, A] the coupled mass
// matrix of Dynamics::coupled_accelerations and D_c, K_c the elastic D, K
// beside a PD law's kd, kp on the free rows: the banded elastic block
// bordered by one row and column per free joint. It is solved through the
// Schur complement of the border, O(n) per solve after nF band solves per
// block at the step (docs/coupled-dynamics.md section 7).
#include <Eigen/LU>
#include <cmath>
#include <complex>

#include "core/integrator.hpp"
#include "core/radau_tableau.hpp"

namespace slidelink::radau {

template <int S>
struct BlockShifts;

template <int S>
class CoupledBorder {
 public:
  static constexpr int blocks = Tableau<S>::blocks;
  using cplx = std::complex<double>;

  explicit CoupledBorder(int capacity) : C_(Eigen::MatrixXd::Zero(capacity, 3)), Z0_(C_) {
    for (int k = 1; k < blocks; ++k) Zc_[k] = Eigen::MatrixXcd::Zero(capacity, 3);
  }

  // The border at dyn's last coupled solve, and the Schur complements of
  // the blocks `real`, `cplx[k]` (factored on dyn.system()). False if one is singular.
  bool build(const Model& m, const Dynamics& dyn, const BlockShifts<S>& sh, const BandMatrix& real,
             const ComplexBandMatrix* cplx_blocks) {
    Ne_ = dyn.elastic_size(), nF_ = dyn.size() - Ne_;
    const Eigen::MatrixXd& C = dyn.coupling_columns();
    A_ = dyn.joint_mass();
    kp_.setZero(), kd_.setZero();
    for (int r = 0; r < nF_; ++r) {
      const ForceLaw& law = m.drives[m.free_index[r]].force;
      if (law.kind == ForceLaw::Kind::pd) kp_[r] = law.kp, kd_[r] = law.kd;
      for (int i = 0; i < Ne_; ++i) C_(i, r) = C(i, r), Z0_(i, r) = C(i, r);
      real.solve(Z0_.col(r).data());
      for (int k = 1; k < blocks; ++k) {
        for (int i = 0; i < Ne_; ++i) Zc_[k](i, r) = C(i, r);
        cplx_blocks[k].solve(Zc_[k].col(r).data());
      }
    }
    bool ok = schur(sh.mu0, Z0_, lu0_);
    for (int k = 1; k < blocks; ++k) ok = ok && schur(sh.mu[k], Zc_[k], luc_[k]);
    return ok;
  }

  // x <- (mu0^2 M_c + mu0 D_c + K_c)^-1 x, x of size Ne + nF; the banded
  // part of the block is `real` (as in build).
  void solve_real(const BandMatrix& real, double mu0, double* x) const { solve(real, mu0, Z0_, lu0_, x); }
  void solve_cplx(int k, const ComplexBandMatrix& block, cplx mu, cplx* x) const { solve(block, mu, Zc_[k], luc_[k], x); }

  // y = M_c x, D_c x, K_c x with M, D, K of sys (x, y of size Ne + nF, not aliased).
  void mass(const System& sys, const double* x, double* y) const {
    sys.M.multiply(x, y);
    for (int r = 0; r < nF_; ++r) {
      const double xr = x[Ne_ + r];
      double yr = 0.0;
      for (int i = 0; i < Ne_; ++i) y[i] -= C_(i, r) * xr, yr -= C_(i, r) * x[i];
      for (int c = 0; c < nF_; ++c) yr += A_(r, c) * x[Ne_ + c];
      y[Ne_ + r] = yr;
    }
  }
  void damping(const System& sys, const double* x, double* y) const {
    if (sys.has_D) sys.D.multiply(x, y);
    else
      for (int i = 0; i < Ne_; ++i) y[i] = 0.0;
    for (int r = 0; r < nF_; ++r) y[Ne_ + r] = kd_[r] * x[Ne_ + r];
  }
  void stiffness(const System& sys, const double* x, double* y) const {
    sys.K.multiply(x, y);
    for (int r = 0; r < nF_; ++r) y[Ne_ + r] = kp_[r] * x[Ne_ + r];
  }

 private:
  // T = mu^2 A + mu kd + kp - mu^4 C^T B^-1 C (B the banded block, Z = B^-1 C);
  // rows of absent joints stay identity.
  template <class T, class Z, class LU>
  bool schur(T mu, const Z& Zm, LU& lu) {
    using Mat = Eigen::Matrix<T, 3, 3>;
    Mat Tm = Mat::Identity();
    const T mu2 = mu * mu;
    for (int r = 0; r < nF_; ++r)
      for (int c = 0; c < nF_; ++c) {
        T ctz = T(0);
        for (int i = 0; i < Ne_; ++i) ctz += C_(i, r) * Zm(i, c);
        Tm(r, c) = mu2 * A_(r, c) - mu2 * mu2 * ctz + (r == c ? mu * kd_[r] + kp_[r] : 0.0);
      }
    lu.compute(Tm);
    const T det = lu.determinant();
    return std::isfinite(std::abs(det)) && std::abs(det) > 0.0;
  }
  // [B, -mu^2 C; -mu^2 C^T, T'] x = w: y = B^-1 w_e, T x_F = w_F + mu^2 C^T y,
  // x_e = y + mu^2 Z x_F.
  template <class T, class Band, class Z, class LU>
  void solve(const Band& B, T mu, const Z& Zm, const LU& lu, T* x) const {
    B.solve(x);
    if (nF_ == 0) return;
    const T mu2 = mu * mu;
    Eigen::Matrix<T, 3, 1> r = Eigen::Matrix<T, 3, 1>::Zero();
    for (int c = 0; c < nF_; ++c) {
      T ct = T(0);
      for (int i = 0; i < Ne_; ++i) ct += C_(i, c) * x[i];
      r[c] = x[Ne_ + c] + mu2 * ct;
    }
    const Eigen::Matrix<T, 3, 1> xF = lu.solve(r);
    for (int i = 0; i < Ne_; ++i) {
      T d = T(0);
      for (int c = 0; c < nF_; ++c) d += Zm(i, c) * xF[c];
      x[i] += mu2 * d;
    }
    for (int c = 0; c < nF_; ++c) x[Ne_ + c] = xF[c];
  }

  int Ne_ = 0, nF_ = 0;
  Eigen::MatrixXd C_;       // capacity x 3: dr/dp''_F at the step end [kg, kg m ...]
  Eigen::Matrix3d A_ = Eigen::Matrix3d::Identity();  // free x free: the free rows' mass [kg m^2, kg ...]
  Eigen::Vector3d kp_ = Eigen::Vector3d::Zero(), kd_ = kp_;  // a PD law's gains per free row [N m/rad, N m s/rad]
  Eigen::MatrixXd Z0_;      // capacity x 3: real block^-1 C [1/s^2 ...]
  Eigen::MatrixXcd Zc_[blocks];  // capacity x 3: complex block k^-1 C (k >= 1)
  Eigen::PartialPivLU<Eigen::Matrix3d> lu0_;            // the real block's Schur complement
  Eigen::PartialPivLU<Eigen::Matrix3cd> luc_[blocks];  // the complex blocks' (k >= 1)
};

}  // namespace slidelink::radau
