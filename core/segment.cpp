#include "core/segment.hpp"

#include "core/element.hpp"

namespace slidelink {

namespace {

// Outer-node Hermite functions (core/element.hpp) on [0, eps] at s = xi / eps,
// and P = dN/deps + dN/dxi = (1 - s) dN/dxi + (0, N_2 / eps).
struct Shape {
  Eigen::Vector2d N, dN, ddN, P;
};
Shape shape(double s, double eps) {
  const double xi = s * eps;
  Shape h;
  h.N = hermite_N(xi, eps).tail<2>();
  h.dN = hermite_dN(xi, eps).tail<2>();
  h.ddN = hermite_ddN(xi, eps).tail<2>();
  h.P = (1 - s) * h.dN + Eigen::Vector2d(0.0, h.N[1] / eps);
  return h;
}

// Exact for every integrand below (polynomials of degree <= 8 in s).
const QuadratureRule& rule() {
  static const QuadratureRule r = gauss_legendre_unit(5);
  return r;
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
  const QuadratureRule& q = rule();
  for (int g = 0; g < q.n; ++g) {
    const Shape h = shape(q.x[g], eps);
    M += q.w[g] * eps * m.beam.mass_per_length * h.N * h.N.transpose();
  }
  return M;
}

double free_segment_kinetic_energy(const Model& m, double eps, const Eigen::Vector2d& q,
                                   const Eigen::Vector2d& qd, double V) {
  double E = 0.0;
  const QuadratureRule& r = rule();
  for (int g = 0; g < r.n; ++g) {
    const Shape h = shape(r.x[g], eps);
    const double u_dot = h.N.dot(qd) + V * h.P.dot(q);
    E += 0.5 * r.w[g] * eps * m.beam.mass_per_length * u_dot * u_dot;
  }
  return E;
}

SegmentTerms free_segment(const Model& m, const Kinematics& k, double eps, const AxialForce& axial, double T_out) {
  const double rho = m.beam.mass_per_length, EI = m.beam.EI, Lh = m.hub.length;
  const double V = k.L.qd, Vd = k.L.qdd, w = k.theta_dot, w2 = w * w, wd = k.theta_ddot;
  Mat2 Me = Mat2::Zero(), Pm = Mat2::Zero(), Pp = Mat2::Zero(), Ke = Mat2::Zero(), Kg = Mat2::Zero();
  Eigen::Vector2d ae = Eigen::Vector2d::Zero(), ee = ae, bP = ae, dP = ae;
  const QuadratureRule& r = rule();
  for (int g = 0; g < r.n; ++g) {
    const double s = r.x[g], xi = s * eps, wt = r.w[g] * eps;
    const Shape h = shape(s, eps);
    const double T = axial.inward(T_out, Lh, xi, eps);  // outboard load plus the segment beyond xi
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
