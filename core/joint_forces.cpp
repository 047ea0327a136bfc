#include "core/joint_forces.hpp"

#include <cmath>
#include <optional>

#include "core/assemble.hpp"
#include "core/element.hpp"

namespace slidelink {

namespace {

// A quantity of one material point with its first and second time
// derivatives; seeded along L instead (L' = 1, q' = 0), d is its partial
// d/dL at fixed q. Exact arithmetic on the derivatives: no differences.
struct Jet {
  double v = 0.0, d = 0.0, dd = 0.0;
};
Jet operator+(Jet a, Jet b) { return {a.v + b.v, a.d + b.d, a.dd + b.dd}; }
Jet operator-(Jet a, Jet b) { return {a.v - b.v, a.d - b.d, a.dd - b.dd}; }
Jet operator*(double c, Jet a) { return {c * a.v, c * a.d, c * a.dd}; }
Jet operator*(Jet a, Jet b) { return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2.0 * a.d * b.d + a.v * b.dd}; }
Jet operator/(Jet a, Jet b) {
  Jet q;
  q.v = a.v / b.v;
  q.d = (a.d - q.v * b.d) / b.v;
  q.dd = (a.dd - 2.0 * q.d * b.d - q.v * b.dd) / b.v;
  return q;
}

// Outer rule: every integrand below is a polynomial of degree <= 7 in the
// element coordinate. Inner rule: the shortening's u'^2 has degree 4.
const QuadratureRule& outer_rule() {
  static const QuadratureRule r = gauss_legendre_unit(5);
  return r;
}
const QuadratureRule& inner_rule() {
  static const QuadratureRule r = gauss_legendre_unit(3);
  return r;
}

// 1/2 int_0^x slope(xi)^2 dxi: how far the deflection pulls the point at x
// back along the hub axis (the axial shortening, docs/model.md section 4's K_g).
template <class Slope>
Jet shortening(Jet x, Slope&& slope) {
  const QuadratureRule& r = inner_rule();
  Jet sum;
  for (int k = 0; k < r.n; ++k) {
    const Jet s = slope(r.x[k] * x);
    sum = sum + r.w[k] * (s * s);
  }
  return 0.5 * (x * sum);
}

// The free segment's field (core/segment.hpp): outer-node Hermite functions
// on [0, eps] from the exit, at s = xi / eps (xi the hub-frame distance
// from the exit). One division per field: the inner points of a point's
// shortening sit at tau s.
struct SegmentField {
  Jet eps, inv_eps, w, th;  // free length and its inverse, outer node's displacement and slope
  SegmentField(Jet e, Jet w_, Jet th_) : eps(e), inv_eps(Jet{1.0, 0.0, 0.0} / e), w(w_), th(th_) {}
  Jet u(Jet s) const {
    const Jet s2 = s * s, s3 = s2 * s;
    return (3.0 * s2 - 2.0 * s3) * w + (eps * (s3 - s2)) * th;
  }
  Jet slope(Jet s) const {
    const Jet s2 = s * s;
    return ((6.0 * s - 6.0 * s2) * inv_eps) * w + (3.0 * s2 - 2.0 * s) * th;
  }
  // 1/2 int_0^xi u'^2 = 1/2 s eps int_0^1 u'(tau s)^2 dtau.
  Jet shortening_at(Jet s) const {
    return shortening(s * eps, [&](Jet x) { return slope(x * inv_eps); });
  }
};

// A material element's field at the outer rule's points: the Hermite
// functions there and the shortening's quadratic forms
// B_p = int_0^{xi_p} N'^T N', B_l over the whole element (all elements are
// equal, so one table per element length).
struct ElementTables {
  Vec4 N[8];
  Mat4 B[8], B_l;
  double l;  // the element length they are for [m]
  explicit ElementTables(double l_) : l(l_) {
    const QuadratureRule& g = outer_rule();
    for (int p = 0; p < g.n; ++p) N[p] = hermite_N(g.x[p] * l, l), B[p] = integral_to(g.x[p] * l, l);
    B_l = integral_to(l, l);
  }
  static Mat4 integral_to(double x, double l) {
    const QuadratureRule& r = inner_rule();
    Mat4 B = Mat4::Zero();
    for (int k = 0; k < r.n; ++k) {
      const Vec4 d = hermite_dN(r.x[k] * x, l);
      B += (r.w[k] * x) * d * d.transpose();
    }
    return B;
  }
};

// 1/2 q^T B q as a time jet, q with its rates.
Jet half_quadratic(const Mat4& B, const Vec4& q, const Vec4& qd, const Vec4& qdd) {
  const Vec4 Bq = B * q, Bqd = B * qd;
  return {0.5 * q.dot(Bq), qd.dot(Bq), qd.dot(Bqd) + qdd.dot(Bq)};
}

// The elastic motion of one material point: u (transverse) and the
// shortening delta with their time derivatives, and their partials along L.
struct PointState {
  Jet u, delta;
  double u_L = 0.0, delta_L = 0.0;
};

// Visits every quadrature point of the beam (inside and outside the hub)
// and the end mass: visit(x1, dm, state), x1 the point's hub-frame position
// [m], dm its mass [kg]. `partials` false skips the d/dL evaluation.
template <class Visit>
void visit_beam(const Model& m, const Kinematics& k, const MeshStatus& s, const ElasticMotion& e, bool partials,
                Visit&& visit) {
  const double l = m.element_length, rho = m.beam.mass_per_length, V = k.L.qd, Vd = k.L.qdd;
  const int n = m.beam.elements, first = s.first_active;
  const QuadratureRule& g = outer_rule();
  // Built once per element length (every run of a model has one); the
  // coupled solve calls this several times per evaluation.
  static thread_local std::optional<ElementTables> cached;
  if (!cached || cached->l != l) cached.emplace(l);
  const ElementTables& tab = *cached;
  auto dof = [&](int j) { return Jet{e.q[j], e.qd[j], e.qdd[j]}; };
  auto dof_L = [&](int j) { return Jet{e.q[j], 0.0, 0.0}; };
  Jet short_in;          // shortening at the current element's inner end (time jet)
  double short_in_L = 0.0;  // and its partial along L
  for (int i = 0; i < n; ++i) {
    const double S_i = k.S + i * l;
    if (i + 1 < first) {  // inside the hub: rigid and straight
      for (int p = 0; p < g.n; ++p) visit(S_i + g.x[p] * l, rho * g.w[p] * l, PointState{});
      continue;
    }
    if (i + 1 == first && m.segment) {  // the free segment and the rest of its element, still inside
      const double eps = s.transition_free, inside = l - eps;
      for (int p = 0; p < g.n; ++p) visit(S_i + g.x[p] * inside, rho * g.w[p] * inside, PointState{});
      const int j = 2 * (i + 1);
      const SegmentField ft({eps, V, Vd}, dof(j), dof(j + 1)), fL({eps, 1.0, 0.0}, dof_L(j), dof_L(j + 1));
      for (int p = 0; p < g.n; ++p) {
        const double xi = g.x[p] * eps;  // material point: xi' = eps' = V
        const Jet s_t = Jet{xi, V, Vd} * ft.inv_eps, s_L = Jet{xi, 1.0, 0.0} * fL.inv_eps;
        PointState st;
        st.u = ft.u(s_t);
        st.delta = ft.shortening_at(s_t);
        if (partials) st.u_L = fL.u(s_L).d, st.delta_L = fL.shortening_at(s_L).d;
        visit(m.hub.length + xi, rho * g.w[p] * eps, st);
      }
      const Jet one{1.0, 0.0, 0.0};  // the outer node: s = 1 whatever eps
      short_in = ft.shortening_at(one);
      if (partials) short_in_L = fL.shortening_at(one).d;
      continue;
    }
    // A free element, or the paper's full-length transition element (its inner node's entries are zero).
    const Vec4 qe = e.q.segment<4>(2 * i), ve = e.qd.segment<4>(2 * i), ae = e.qdd.segment<4>(2 * i);
    for (int p = 0; p < g.n; ++p) {
      PointState st;
      st.u = {tab.N[p].dot(qe), tab.N[p].dot(ve), tab.N[p].dot(ae)};
      st.delta = short_in + half_quadratic(tab.B[p], qe, ve, ae);
      st.delta_L = short_in_L;
      visit(S_i + g.x[p] * l, rho * g.w[p] * l, st);
    }
    short_in = short_in + half_quadratic(tab.B_l, qe, ve, ae);
  }
  if (m.beam.end_mass != 0.0) {
    PointState st;
    st.u = dof(m.dofs - 2);
    st.delta = short_in;
    st.delta_L = short_in_L;
    if (m.formulation == Formulation::paper) {
      // The paper pulls its end mass back by 1/2 L w'_tip^2 (its eq. 63's
      // (S_e - L_h) q'_e term in the tip slope row), not by the beam's shortening.
      const Jet slope = dof(m.dofs - 1), L{k.L.q, V, Vd};
      st.delta = 0.5 * (L * (slope * slope));
      st.delta_L = 0.5 * slope.v * slope.v;
    }
    visit(k.S + m.beam.length, m.beam.end_mass, st);
  }
}

// The outer node's [w, w'] of the transition element, if any.
Eigen::Vector2d transition_node(const MeshStatus& s, const Eigen::VectorXd& q) {
  if (s.transition < 0) return Eigen::Vector2d::Zero();
  return q.segment<2>(2 * (s.transition + 1));
}

// The paper's convective velocity S' u_x e2 (docs/model.md section 5) adds
// dT = S' int u_x (v_perp + theta' x1 + u_t) dm + 1/2 S'^2 int u_x^2 dm to the
// kinetic energy; its elastic rows are what core/assemble.cpp adds with c = 1.
// These are the integrals its rigid rows need, each with its time rate, from
// the same element matrices (b, d, C, B) as the assembly. Every element of
// the paper's mesh is material, so nothing here depends on L at fixed q but x1.
struct Convective {
  double Phi0 = 0.0, Phi0_d = 0.0;  // int u_x dm and its rate [kg, kg/s]
  double Phi1 = 0.0, Phi1_q = 0.0;  // int x1 u_x dm, and the same with u_x at q' [kg m, kg m/s]
  double Psi = 0.0, Psi_d = 0.0;    // int u_x u_t dm and its rate [kg m/s, kg m/s^2]
  double B2 = 0.0, B2_d = 0.0;      // int u_x^2 dm and its rate [kg, kg/s]
};

Convective convective_integrals(const Model& m, const Kinematics& k, const ElasticMotion& e) {
  const ElementMatrices& em = m.em;
  Convective c;
  for (int i = 0; i < m.beam.elements; ++i) {  // frozen entries are zero: inside the hub adds nothing
    const Vec4 q = e.q.segment<4>(2 * i), v = e.qd.segment<4>(2 * i), a = e.qdd.segment<4>(2 * i);
    const Vec4 x1b = (k.S + i * m.element_length) * em.b + em.d, Ctq = em.C.transpose() * q;
    c.Phi0 += em.b.dot(q), c.Phi0_d += em.b.dot(v);
    c.Phi1 += x1b.dot(q), c.Phi1_q += x1b.dot(v);
    c.Psi += v.dot(Ctq), c.Psi_d += a.dot(Ctq) + v.dot(em.C.transpose() * v);
    c.B2 += q.dot(em.B * q), c.B2_d += 2.0 * q.dot(em.B * v);
  }
  const double me = m.beam.end_mass;
  if (me != 0.0) {  // u_x = the tip slope, u_t = the tip's rate
    const int iw = m.dofs - 2, is = m.dofs - 1;
    const double Se = k.S + m.beam.length, th = e.q[is], thd = e.qd[is], wd = e.qd[iw], wdd = e.qdd[iw];
    c.Phi0 += me * th, c.Phi0_d += me * thd;
    c.Phi1 += me * Se * th, c.Phi1_q += me * Se * thd;
    c.Psi += me * th * wd, c.Psi_d += me * (thd * wd + th * wdd);
    c.B2 += me * th * th, c.B2_d += 2.0 * me * th * thd;
  }
  return c;
}

}  // namespace

namespace {

template <bool kEnergy>
InverseDynamics rigid_rows(const Model& m, const Kinematics& k, const MeshStatus& s, const ElasticMotion& e) {
  const bool paper = m.formulation == Formulation::paper;
  const double w = k.theta_dot, w2 = w * w, wd = k.theta_ddot, Sd = k.L.qd, Sdd = k.L.qdd;
  const double g1 = m.gravity.dot(k.e1), g2 = m.gravity.dot(k.e2), go = m.gravity.dot(k.o);
  // What the elastic terms feel of gravity: nothing in the paper's model.
  const double ge1 = paper ? 0.0 : g1, ge2 = paper ? 0.0 : g2;
  const double v_par = k.o_dot.dot(k.e1), v_perp = k.v_perp;
  // The rows at second order in (u, delta): Q_L = int dr/dL . (r'' - g) dm,
  // Q_theta = int dr/dtheta . (r'' - g) dm, F = int (r'' - g) dm, hub frame
  // (docs/coupled-dynamics.md, section 3); T and V to the same order.
  double QL = 0.0, Qth = 0.0, F1 = 0.0, F2 = 0.0, T = 0.0, V = 0.0;
  visit_beam(m, k, s, e, true, [&](double x1, double dm, const PointState& p) {
    const double u = p.u.v, ud = p.u.d, udd = p.u.dd, de = p.delta.v, ded = p.delta.d, dedd = p.delta.dd;
    const double A1r = k.a_par + Sdd - x1 * w2, A2r = k.a_perp + 2.0 * Sd * w + x1 * wd;  // rigid, no gravity
    const double A1_0 = A1r - g1, A2_0 = A2r - g2, A1e = A1r - ge1, A2e = A2r - ge2;
    const double A1_1 = -2.0 * ud * w - u * wd, A2_1 = udd - u * w2;
    const double A1_2 = -dedd + de * w2, A2_2 = -2.0 * ded * w - de * wd;
    QL += dm * (A1_0 + A1_1 + A1_2 - p.delta_L * A1e + p.u_L * (A2e + A2_1));
    Qth += dm * (x1 * (A2_0 + A2_1 + A2_2) - de * A2e - u * (A1e + A1_1));
    F1 += dm * (A1_0 + A1_1 + A1_2);
    F2 += dm * (A2_0 + A2_1 + A2_2);
    if (!kEnergy) return;
    const double V1 = v_par + Sd, V2 = v_perp + w * x1;  // rigid velocity, hub frame
    T += dm * (0.5 * (V1 * V1 + V2 * V2) - V1 * (w * u + ded) + 0.5 * w2 * u * u + V2 * (ud - w * de) + 0.5 * ud * ud);
    V -= dm * (go + g1 * x1 - ge1 * de + ge2 * u);
  });
  // Bending; the transition element's stiffness changes with its free length eps = L - const.
  if (kEnergy) V += bending_energy(m, s, e.q);
  if (s.transition >= 0) {
    const Eigen::Vector2d qo = transition_node(s, e.q);
    QL += 0.5 * qo.dot(transition_stiffness_rate(m.beam.EI, s.transition_free) * qo);
  }
  // The shoulder moves the hub-frame origin: do/dtheta1 = l_s (sin theta2 e1 + cos theta2 e2).
  const double ls = m.arm.shoulder_length, s2 = std::sin(k.theta2.q), c2 = std::cos(k.theta2.q), w1 = k.theta1.qd;
  const double hub_F1 = m.hub.mass * (k.a_par - g1), hub_F2 = m.hub.mass * (k.a_perp - g2);
  double Q1_extra = 0.0;  // theta1's row beyond theta2's (the convective term's v_perp)
  if (paper) {
    // Lagrange's rows d/dt(dT/dp') - dT/dp of the convective dT, with
    // S' = L', theta' = theta1' + theta2', v_perp = l_s theta1' cos theta2.
    const Convective c = convective_integrals(m, k, e);
    const double th2d = k.theta2.qd;  // theta1' is w1
    const double vp_d = ls * (k.theta1.qdd * c2 - w1 * th2d * s2);  // v_perp'
    const double Phi1_d = Sd * c.Phi0 + c.Phi1_q;                        // x1' = S' for every point
    const double dPL = vp_d * c.Phi0 + v_perp * c.Phi0_d + wd * c.Phi1 + w * Phi1_d + c.Psi_d + Sdd * c.B2 +
                       Sd * c.B2_d;  // d/dt dT/dL'
    QL += dPL - Sd * w * c.Phi0;                                          // dT/dL = S' theta' Phi0
    Qth += Sdd * c.Phi1 + Sd * Phi1_d + Sd * ls * w1 * s2 * c.Phi0;   // d/dt(S' Phi1) - dT/dtheta2
    // theta1's row: d/dt(S' Phi1 + S' l_s cos theta2 Phi0), dT/dtheta1 = 0.
    Q1_extra = ls * ((Sdd * c2 - Sd * s2 * w) * c.Phi0 + Sd * c2 * c.Phi0_d);
    if (kEnergy) T += Sd * (v_perp * c.Phi0 + w * c.Phi1 + c.Psi) + 0.5 * Sd * Sd * c.B2;
  }
  InverseDynamics r;
  r.joints.slide_force = QL;
  r.joints.torque2 = Qth + m.hub.inertia * wd;
  r.joints.torque1 = r.joints.torque2 + ls * (s2 * (F1 + hub_F1) + c2 * (F2 + hub_F2)) +
                     m.arm.shoulder_inertia * k.theta1.qdd - m.arm.shoulder_mass * 0.5 * ls * (s2 * g1 + c2 * g2) +
                     Q1_extra;
  T += 0.5 * m.hub.mass * k.o_dot.squaredNorm() + 0.5 * m.hub.inertia * w2 + 0.5 * m.arm.shoulder_inertia * w1 * w1;
  V -= m.hub.mass * go + m.arm.shoulder_mass * 0.5 * go;
  r.energy = T + V;
  return r;
}

}  // namespace

InverseDynamics inverse_dynamics(const Model& m, const Kinematics& k, const MeshStatus& s, const ElasticMotion& e) {
  return rigid_rows<true>(m, k, s, e);
}

// The coupled solve's columns need the forces only.
JointForces joint_forces(const Model& m, const Kinematics& k, const MeshStatus& s, const ElasticMotion& e) {
  return rigid_rows<false>(m, k, s, e).joints;
}


}  // namespace slidelink
