#pragma once
// The spectral reference's equations (docs/model.md section 7a): the free part
// x in [0, L(t)] described in eta = x / L, w(x, t) = sum_k phi_k(eta) a_k(t).
// A material point has eta' = (1 - eta) L'/L, so its transverse rate is
//   Dw/Dt = phi a' + (1 - eta) (V / L) phi' a,        V = L'.
// Lagrange's equations of the whole beam (the part inside the hub is straight,
// the basis is clamped at the exit, so only the free part depends on a) with
//   T = 1/2 int rho [(c + theta' x + Dw/Dt)^2 + (v_par + V - theta' w)^2] dx
//       + 1/2 m_e [(c + theta' L + w_tip')^2 + (v_par + V - theta' w_tip)^2],
//   U = 1/2 int EI w_xx^2 + 1/2 int T_ax(x) w_x^2 - int rho g_perp w - m_e g_perp w_tip,
//   c = v_perp + theta' L_h, T_ax the axial force from the rigid motion,
// give  M a'' + D a' + K a = f  with (B = basis_integrals, A = V' + a_par - g_par)
//   M = rho L M0 + m_e t t^T                          (t = phi(1))
//   D = rho V (M0 + G - G^T)
//   K = EI / L^3 I + rho V' G - rho V^2 / L H - theta'^2 (rho L M0 + m_e t t^T)
//       + 1/L [T_tip B0 + rho L (theta'^2 L_h - A) B1 + 1/2 rho L^2 theta'^2 B2]
//   f = -rho L [(a_perp + theta'' L_h + 2 theta' V - g_perp) p + theta'' L r]
//       - m_e (a_perp + theta'' (L_h + L) + 2 theta' V - g_perp) t,
//   T_tip = m_e (theta'^2 (L_h + L) - A).
// Consistent formulation only. Shares only the case and the kinematics with
// the FE model: no transition element, no node events.

#include <Eigen/Core>

#include "core/kinematics.hpp"
#include "core/spectral/basis.hpp"

namespace slidelink::spectral {

struct System {
  Eigen::MatrixXd M, D, K;  // P x P [kg, kg/s, N/m] per unit amplitude of a (a in m)
  Eigen::VectorXd f;        // P [N]
  explicit System(int P) : M(P, P), D(P, P), K(P, P), f(P) {}
};

// M, D, K, f at the instant k (no allocation: sys is sized P).
void assemble(const Model& m, const BasisIntegrals& B, const Kinematics& k, System& sys);

// Initial state (docs/model.md section 6): the static tip-load shape scaled to
// the initial tip deflection (exact: a cubic), and the rates that make the
// material velocity zero in the kinetic-energy norm, M a' = -rho V G a (the
// clamp lets a sliding beam's material rate of slope at the exit be V w_xx,
// so "zero everywhere" is reached only in that norm).
void initial_state(const Model& m, const BasisIntegrals& B, Eigen::VectorXd& a, Eigen::VectorXd& ad);

// Tip deflection [m], tip slope [rad] and the curvature at the exit [1/m].
inline double tip_deflection(const BasisIntegrals& B, const Eigen::VectorXd& a) { return B.tip.dot(a); }
inline double tip_slope(const BasisIntegrals& B, const Eigen::VectorXd& a, double L) {
  return B.tip_slope.dot(a) / L;
}
inline double exit_curvature(const BasisIntegrals& B, const Eigen::VectorXd& a, double L) {
  return B.exit_curv.dot(a) / (L * L);
}

// Elastic energy of the free part, 1/2 int rho (Dw/Dt)^2 + 1/2 int EI w_xx^2
// + 1/2 m_e w_tip'^2 (the FE model's elastic_energy, core/assemble.hpp). [J]
double elastic_energy(const Model& m, const BasisIntegrals& B, const Eigen::VectorXd& a,
                      const Eigen::VectorXd& ad, double L, double V);

}  // namespace slidelink::spectral
