#include "core/spectral/forces.hpp"

#include <cmath>

#include "core/profile.hpp"

namespace slidelink::spectral {

namespace {

// A scalar with its first and second derivatives along one seed: time (the
// motion's rates) or one coordinate (d its partial, dd unused).
struct Jet2 {
  double v = 0.0, d = 0.0, dd = 0.0;
};
Jet2 operator+(Jet2 a, Jet2 b) { return {a.v + b.v, a.d + b.d, a.dd + b.dd}; }
Jet2 operator-(Jet2 a, Jet2 b) { return {a.v - b.v, a.d - b.d, a.dd - b.dd}; }
Jet2 operator*(double c, Jet2 a) { return {c * a.v, c * a.d, c * a.dd}; }
Jet2 operator*(Jet2 a, Jet2 b) { return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2.0 * a.d * b.d + a.v * b.dd}; }
Jet2 constant(double v) { return {v, 0.0, 0.0}; }
Jet2 reciprocal(Jet2 a) {
  const double r = 1.0 / a.v;
  return {r, -a.d * r * r, (2.0 * a.d * a.d * r - a.dd) * r * r};
}
Jet2 cos_of(Jet2 a) {
  const double c = std::cos(a.v), s = std::sin(a.v);
  return {c, -s * a.d, -c * a.d * a.d - s * a.dd};
}
Jet2 sin_of(Jet2 a) {
  const double c = std::cos(a.v), s = std::sin(a.v);
  return {s, c * a.d, -s * a.d * a.d + c * a.dd};
}

// A field f(eta, t) = phi(eta) . a(t) along a path eta(t): from its partials
// F (value), F_e, F_ee (in eta) and F_t, F_et, F_tt (through a', a'').
struct FieldPartials {
  double F, Fe, Fee, Ft, Fet, Ftt;
};
Jet2 along(const FieldPartials& f, Jet2 eta) {
  return {f.F, f.Fe * eta.d + f.Ft, f.Fee * eta.d * eta.d + f.Fe * eta.dd + 2.0 * f.Fet * eta.d + f.Ftt};
}
// The same field with a held fixed (a partial along a coordinate, not time).
FieldPartials frozen(FieldPartials f) { return {f.F, f.Fe, f.Fee, 0.0, 0.0, 0.0}; }

struct Vec2J {
  Jet2 x, y;
};

// The hub frame along one seed: o(theta1) and cos, sin of theta, as jets.
struct Frame {
  Jet2 ox, oy, c, s;
};
Frame frame(double ls, Jet2 th1, Jet2 th) { return {ls * cos_of(th1), ls * sin_of(th1), cos_of(th), sin_of(th)}; }

// Global position of a point at hub-frame axial position x1 - delta and
// transverse u: r = o(theta1) + (x1 - delta) e1(theta) + u e2(theta).
Vec2J position(const Frame& f, Jet2 x1, Jet2 u, Jet2 delta) {
  const Jet2 ax = x1 - delta;
  return {f.ox + ax * f.c - u * f.s, f.oy + ax * f.s + u * f.c};
}

constexpr int kEps = 5;  // epsilon = -2, -1, 0, 1, 2
constexpr double kEpsilon[kEps] = {-2.0, -1.0, 0.0, 1.0, 2.0};

// c0 + c1 + c2 of a polynomial of degree <= 4 from its values at epsilon = -2..2.
double second_order(const double (&y)[kEps]) {
  const double c0 = y[2], E1 = 0.5 * (y[3] + y[1]), E2 = 0.5 * (y[4] + y[0]);
  const double O1 = 0.5 * (y[3] - y[1]), O2 = 0.5 * (y[4] - y[0]);
  const double c1 = (8.0 * O1 - O2) / 6.0, c2 = (16.0 * (E1 - c0) - (E2 - c0)) / 12.0;
  return c0 + c1 + c2;
}

}  // namespace

namespace {
// P_0 .. P_{n-1} at x in [-1, 1].
void legendre_values(double x, int n, Eigen::VectorXd& out) {
  out.resize(n);
  out[0] = 1.0;
  if (n > 1) out[1] = x;
  for (int j = 1; j + 1 < n; ++j) out[j + 1] = ((2 * j + 1) * x * out[j] - j * out[j - 1]) / (j + 1);
}
}  // namespace

JointForceEvaluator::JointForceEvaluator(const Model& m, int P)
    : m_(m), P_(P), out_(gauss_legendre(P + 3)), hub_(gauss_legendre(3)) {
  // Exact rules: at fixed time each second-order coefficient is a polynomial
  // in eta of degree <= 2P + 2 (P + 2 points), the part inside the hub of
  // degree 2 in s.
  n_o_ = static_cast<int>(out_.x.size());
  const int rows = n_o_ + 1;
  phi_.resize(rows, P), d1_.resize(rows, P), d2_.resize(rows, P);
  for (int g = 0; g < rows; ++g) {
    const double eta = g < n_o_ ? out_.x[static_cast<size_t>(g)] : 1.0;  // the last row: the tip
    const BasisValues b = basis_at(P, eta);
    phi_.row(g) = b.phi.transpose(), d1_.row(g) = b.d1.transpose(), d2_.row(g) = b.d2.transpose();
  }
  // The shortening's integrand (phi'.a)^2 and its rates are polynomials of
  // degree 2P in z: sampled at N = 2P + 1 Gauss nodes they are interpolated
  // exactly, and int_0^eta of the interpolant is a fixed matrix W. Through
  // the orthonormal p_j = sqrt(2j + 1) P_j(2z - 1): the Lagrange function of
  // node m is w_m sum_j p_j(z_m) p_j(z) (Gauss' discrete orthogonality), and
  // int_0^eta p_j = sqrt(2j + 1) / 2 (P_{j+1} - P_{j-1}) / (2j + 1) at 2 eta - 1.
  const Quadrature zq = gauss_legendre(2 * P + 1);
  n_z_ = static_cast<int>(zq.x.size());
  const int N = n_z_;
  zd1_.resize(N, P);
  Eigen::MatrixXd Pz(N, N), I(rows, N);
  Eigen::VectorXd leg;
  for (int q = 0; q < N; ++q) {
    zd1_.row(q) = basis_at(P, zq.x[static_cast<size_t>(q)]).d1.transpose();
    legendre_values(2.0 * zq.x[static_cast<size_t>(q)] - 1.0, N, leg);
    for (int j = 0; j < N; ++j) Pz(q, j) = std::sqrt(2.0 * j + 1.0) * leg[j] * zq.w[static_cast<size_t>(q)];
  }
  for (int g = 0; g < rows; ++g) {
    const double x = 2.0 * (g < n_o_ ? out_.x[static_cast<size_t>(g)] : 1.0) - 1.0;
    legendre_values(x, N + 1, leg);
    for (int j = 0; j < N; ++j)
      I(g, j) = 0.5 * std::sqrt(2.0 * j + 1.0) * (j == 0 ? x + 1.0 : (leg[j + 1] - leg[j - 1]) / (2 * j + 1));
  }
  W_ = I * Pz.transpose();
  A_.resize(P, 3);
  U0_.resize(rows, 3), U1_.resize(rows, 3), U2_.resize(rows, 3);
  Z_.resize(N, 3), g_.resize(N, 3), G_.resize(rows, 3);
}

ForceSample JointForceEvaluator::at(double t, const Eigen::VectorXd& a, const Eigen::VectorXd& ad,
                                    const Eigen::VectorXd& add) {
  return at(evaluate(m_.theta1, t), evaluate(m_.theta2, t), evaluate(m_.slide, t), a, ad, add);
}

ForceSample JointForceEvaluator::at(const JointValue& theta1, const JointValue& theta2, const JointValue& Lv,
                                    const Eigen::VectorXd& a, const Eigen::VectorXd& ad,
                                    const Eigen::VectorXd& add) {
  const Model& m = m_;
  const double rho = m.beam.mass_per_length, Lt = m.beam.length, Lh = m.hub.length, me = m.beam.end_mass;
  const double ls = m.arm.shoulder_length, EI = m.beam.EI, L = Lv.q;
  const double gx = m.gravity.x(), gy = m.gravity.y();
  A_.col(0) = a, A_.col(1) = ad, A_.col(2) = add;
  U0_.noalias() = phi_ * A_, U1_.noalias() = d1_ * A_, U2_.noalias() = d2_ * A_;
  // int_0^eta (phi'.a)^2 and its time rates at fixed eta (through a', a'').
  Z_.noalias() = zd1_ * A_;
  g_.col(0) = Z_.col(0).array().square();
  g_.col(1) = 2.0 * Z_.col(0).cwiseProduct(Z_.col(1));
  g_.col(2) = 2.0 * (Z_.col(1).array().square() + Z_.col(0).array() * Z_.col(2).array());
  G_.noalias() = W_ * g_;

  // Joint jets along time and along each coordinate (index 0 time, 1 theta1, 2 theta2, 3 L).
  const Jet2 t1{theta1.q, theta1.qd, theta1.qdd}, th{theta1.q + theta2.q, theta1.qd + theta2.qd,
                                                     theta1.qdd + theta2.qdd};
  const Jet2 Ljt{L, Lv.qd, Lv.qdd}, LL{L, 1.0, 0.0};
  const Jet2 th1_seed[4] = {t1, {theta1.q, 1.0, 0.0}, constant(theta1.q), constant(theta1.q)};
  const Jet2 th_seed[4] = {th, {th.v, 1.0, 0.0}, {th.v, 1.0, 0.0}, constant(th.v)};
  const Jet2 inv_t = reciprocal(Ljt), inv_L = reciprocal(LL);
  Frame fr[4];
  for (int j = 0; j < 4; ++j) fr[j] = frame(ls, th1_seed[j], th_seed[j]);

  double Q[kEps][3] = {}, T[kEps] = {}, V[kEps] = {};
  // One point of mass dm: its local jets along time (index 0) and L (index 1)
  // of x1, u and delta, u and delta at epsilon = 1 (scaled as eps, eps^2).
  auto add_point = [&](double dm, const Jet2 (&x1)[2], const Jet2 (&u)[2], const Jet2 (&de)[2]) {
    for (int e = 0; e < kEps; ++e) {
      const double ep = kEpsilon[e], ep2 = ep * ep;
      const Vec2J r = position(fr[0], x1[0], ep * u[0], ep2 * de[0]);
      const double ax = r.x.dd - gx, ay = r.y.dd - gy;
      for (int j = 1; j <= 3; ++j) {
        // theta partials at fixed x1, u, delta (their values); L's through its own jets.
        const bool alongL = j == 3;
        const Jet2 x = alongL ? x1[1] : constant(x1[0].v), uu = alongL ? ep * u[1] : constant(ep * u[0].v),
                   dd = alongL ? ep2 * de[1] : constant(ep2 * de[0].v);
        const Vec2J rj = position(fr[j], x, uu, dd);
        Q[e][j - 1] += dm * (rj.x.d * ax + rj.y.d * ay);
      }
      T[e] += 0.5 * dm * (r.x.d * r.x.d + r.y.d * r.y.d);
      V[e] -= dm * (gx * r.x.v + gy * r.y.v);
    }
  };

  // The free part (outer points) and the tip (last row, eta = 1, the end mass).
  const Jet2 zero2[2] = {};
  for (int g = 0; g <= n_o_; ++g) {
    const bool tip = g == n_o_;
    if (tip && me == 0.0) break;
    const double eta_g = tip ? 1.0 : out_.x[static_cast<size_t>(g)];
    const double dm = tip ? me : rho * L * out_.w[static_cast<size_t>(g)];
    const double c = (1.0 - eta_g) * L;  // L_t - s: fixed for the material point
    // eta = 1 - (L_t - s) / L, x1 = L_h + L - (L_t - s).
    const Jet2 E[2] = {constant(1.0) - c * inv_t, constant(1.0) - c * inv_L};
    const Jet2 x1[2] = {constant(Lh - c) + Ljt, constant(Lh - c) + LL};
    const FieldPartials fu{U0_(g, 0), U1_(g, 0), U2_(g, 0), U0_(g, 1), U1_(g, 1), U0_(g, 2)};
    const Jet2 u[2] = {along(fu, E[0]), along(frozen(fu), E[1])};
    // delta = G / 2L, G = int_0^eta (phi'.a)^2 along eta(t): G_eta = (phi'.a)^2 at eta.
    const double w1 = U1_(g, 0), w2 = U2_(g, 0), w1t = U1_(g, 1);
    const FieldPartials fG{G_(g, 0), w1 * w1, 2.0 * w1 * w2, G_(g, 1), 2.0 * w1 * w1t, G_(g, 2)};
    const Jet2 de[2] = {0.5 * (inv_t * along(fG, E[0])), 0.5 * (inv_L * along(frozen(fG), E[1]))};
    add_point(dm, x1, u, de);
  }
  // Inside the hub: straight, s in [0, L_t - L], x1 = L_h + L - L_t + s.
  const double inside = Lt - L;
  for (size_t g = 0; g < hub_.x.size(); ++g) {
    const double s = hub_.x[g] * inside;
    const Jet2 x1[2] = {constant(Lh - Lt + s) + Ljt, constant(Lh - Lt + s) + LL};
    add_point(rho * inside * hub_.w[g], x1, zero2, zero2);
  }
  // The hub's mass at o (x1 = 0, no slide).
  if (m.hub.mass != 0.0) add_point(m.hub.mass, zero2, zero2, zero2);

  ForceSample out;
  double q1[kEps], q2[kEps], qL[kEps];
  const double aa = a.squaredNorm();
  for (int e = 0; e < kEps; ++e) {
    const double ep2 = kEpsilon[e] * kEpsilon[e];
    V[e] += 0.5 * EI * ep2 * aa / (L * L * L);  // int EI w_xx^2 / 2: the curvatures are orthonormal
    q1[e] = Q[e][0], q2[e] = Q[e][1], qL[e] = Q[e][2] - 1.5 * EI * ep2 * aa / (L * L * L * L);
    T[e] += V[e];
  }
  // Hub rotation, shoulder inertia, and the shoulder's weight at o / 2.
  const double Jh = m.hub.inertia, Js = m.arm.shoulder_inertia, ms = m.arm.shoulder_mass;
  const double s1 = std::sin(theta1.q), c1 = std::cos(theta1.q);
  const double do_g = ls * (-s1 * gx + c1 * gy);  // g . do/dtheta1
  out.joints.torque2 = second_order(q2) + Jh * th.dd;
  out.joints.torque1 = second_order(q1) + Jh * th.dd + Js * theta1.qdd - 0.5 * ms * do_g;
  out.joints.slide_force = second_order(qL);
  out.energy = second_order(T) + 0.5 * Jh * th.d * th.d + 0.5 * Js * theta1.qd * theta1.qd -
               0.5 * ms * ls * (c1 * gx + s1 * gy);
  return out;
}

}  // namespace slidelink::spectral
