#include "core/segment.hpp"

#include <array>

namespace slidelink {

namespace {

// 5-point Gauss-Legendre on [0, 1].
constexpr std::array<double, 5> kX = {0.04691007703066800, 0.23076534494715845, 0.5,
                                      0.76923465505284155, 0.95308992296933200};
constexpr std::array<double, 5> kW = {0.11846344252809454, 0.23931433524968324, 0.28444444444444444,
                                      0.23931433524968324, 0.11846344252809454};

// Outer-node Hermite functions on [0, eps] at s = xi / eps, and P = dN/deps + dN/dxi.
struct Shape {
  Eigen::Vector2d N, dN, ddN, P;
};
Shape shape(double s, double eps) {
  const double n3 = 3 * s * s - 2 * s * s * s, d3 = 6 * s - 6 * s * s, dd3 = 6 - 12 * s;
  const double n4 = s * s * s - s * s, d4 = 3 * s * s - 2 * s, dd4 = 6 * s - 2;
  Shape h;
  h.N = {n3, eps * n4};
  h.dN = {d3 / eps, d4};
  h.ddN = {dd3 / (eps * eps), dd4 / eps};
  h.P = {(1 - s) * d3 / eps, n4 + (1 - s) * d4};
  return h;
}

// d/deps of integrals whose entries scale as eps^(base + p_i + p_j), p = (0, 1):
// the derivative is (base + p_i + p_j) / eps times the entry.
Mat2 ddeps(const Mat2& Q, double base, double eps) {
  Mat2 d;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) d(i, j) = (base + i + j) / eps * Q(i, j);
  return d;
}
Eigen::Vector2d ddeps(const Eigen::Vector2d& q, double base, double eps) {
  return {base / eps * q[0], (base + 1) / eps * q[1]};
}

}  // namespace

Mat2 free_segment_mass(const Model& m, double eps) {
  Mat2 M = Mat2::Zero();
  for (int g = 0; g < 5; ++g) {
    const Shape h = shape(kX[g], eps);
    M += kW[g] * eps * m.beam.mass_per_length * h.N * h.N.transpose();
  }
  return M;
}

double free_segment_kinetic_energy(const Model& m, double eps, const Eigen::Vector2d& q,
                                   const Eigen::Vector2d& qd, double V) {
  double E = 0.0;
  for (int g = 0; g < 5; ++g) {
    const Shape h = shape(kX[g], eps);
    const double u_dot = h.N.dot(qd) + V * h.P.dot(q);
    E += 0.5 * kW[g] * eps * m.beam.mass_per_length * u_dot * u_dot;
  }
  return E;
}

SegmentTerms free_segment(const Model& m, const Kinematics& k, double eps, double T_out) {
  const double rho = m.beam.mass_per_length, EI = m.beam.EI, Lh = m.hub.length;
  const double V = k.L.qd, Vd = k.L.qdd, w = k.theta_dot, w2 = w * w, wd = k.theta_ddot;
  const double A = Vd + k.a_par - k.g_par;  // axial acceleration less gravity [m/s^2]
  Mat2 Me = Mat2::Zero(), Pm = Mat2::Zero(), Pp = Mat2::Zero(), Ke = Mat2::Zero(), Kg = Mat2::Zero();
  Eigen::Vector2d ae = Eigen::Vector2d::Zero(), ee = ae, bP = ae, dP = ae;
  for (int g = 0; g < 5; ++g) {
    const double s = kX[g], xi = s * eps, wt = kW[g] * eps;
    const Shape h = shape(s, eps);
    // Axial force at xi: outboard load plus the segment's own inertia beyond xi.
    const double T = T_out + rho * ((w2 * Lh - A) * (eps - xi) + 0.5 * w2 * (eps * eps - xi * xi));
    Me += wt * rho * h.N * h.N.transpose();
    Pm += wt * rho * h.N * h.P.transpose();
    Pp += wt * rho * h.P * h.P.transpose();
    Ke += wt * EI * h.ddN * h.ddN.transpose();
    Kg += wt * T * h.dN * h.dN.transpose();
    ae += wt * rho * h.N;
    ee += wt * rho * xi * h.N;
    bP += wt * rho * h.P;
    dP += wt * rho * xi * h.P;
  }
  // Rates of the eps-dependent integrals (eps' = V), from their power laws.
  const Mat2 Me_d = V * ddeps(Me, 1, eps), Pm_d = V * ddeps(Pm, 0, eps);
  const Eigen::Vector2d ae_d = V * ddeps(ae, 1, eps), ee_d = V * ddeps(ee, 2, eps);
  const double c = k.v_perp + w * Lh;                                 // rigid transverse velocity at the exit
  const double c_d = k.a_perp - w * k.o_dot.dot(k.e1) + wd * Lh;      // its rate
  const double v_par = k.o_dot.dot(k.e1);

  SegmentTerms t;
  t.M = Me;
  t.D = Me_d + V * (Pm - Pm.transpose());
  t.K = Ke + Kg - w2 * Me + Vd * Pm + V * Pm_d - V * V * Pp;
  t.f = -ae_d * c - ae * c_d - wd * ee - w * ee_d + V * (bP * c + w * dP) - w * (v_par + V) * ae +
        k.g_perp * ae;
  return t;
}

}  // namespace slidelink
