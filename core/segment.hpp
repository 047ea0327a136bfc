#pragma once
// The free-segment transition element (consistent formulation): the free part
// of the transition element, [L_h, L_h + eps] in the hub frame, as its own
// Hermite element of length eps clamped at the exit, with mass, stiffness and
// geometric stiffness all over eps, and the convective terms of a segment
// whose inner end stays at the exit while material flows through it.
//
// On the segment u(xi, t) = N(xi; eps) q, q = [w, w'] of the outer node (a
// material node). The material rate is Du/Dt = N qd + V P q with
// P = dN/deps + dN/dxi, V = eps' = L'. Lagrange on
//   T = 1/2 int rho [(c + theta' xi + N qd + V P q)^2 + (v_par + V - theta' u)^2],
//   c = v_perp + theta' L_h,
// with V = 1/2 int EI u''^2 + 1/2 int T(xi) u'^2 - int rho g_perp u, gives
//   M qdd + D qd + K q = f  with
//   M = Me, D = Me' + V (Pm - Pm^T),
//   K = Ke + Kg - theta'^2 Me + V' Pm + V Pm' - V^2 Pp,
//   f = -ae' c - ae c' - theta'' ee - theta' ee' + V (bP c + theta' dP)
//       - theta' (v_par + V) ae + g_perp ae.
// The inflow boundary carries no virtual displacement (u = u' = 0 there), so
// Lagrange's equations hold for this open segment without flux terms.

#include "core/kinematics.hpp"

namespace slidelink {

struct SegmentTerms {
  Mat2 M;  // mass [kg, kg m; kg m, kg m^2]
  Mat2 D;  // velocity coupling (not skew: mass flows in) [kg/s ...]
  Mat2 K;  // stiffness [N/m ...]
  Eigen::Vector2d f;  // generalized force [N, N m]
};

// eps: free length [m]; axial: the axial force law at this instant; T_out:
// the force it gives at the segment's outer end (elements beyond, end mass) [N].
SegmentTerms free_segment(const Model& m, const Kinematics& k, double eps, const AxialForce& axial, double T_out);

// Mass alone (for the per-segment mass matrix and modal analysis).
Mat2 free_segment_mass(const Model& m, double eps);

// 1/2 int rho (N qd + V P q)^2 over the segment. [J]
double free_segment_kinetic_energy(const Model& m, double eps, const Eigen::Vector2d& q,
                                   const Eigen::Vector2d& qd, double V);

}  // namespace slidelink
