#include "core/assemble.hpp"

#include <algorithm>

#include "core/segment.hpp"

namespace slidelink {

namespace {

// Element range that touches active DOFs and the active row of element i's first DOF.
int first_element(const MeshStatus& s) { return s.transition >= 0 ? s.transition : s.first_active; }
int row_of(const MeshStatus& s, int element) { return 2 * element - s.dof_offset; }

// Bending stiffness of element i: the transition element's outer block uses its free length.
// The free segment replaces the transition element's whole contribution.
bool is_segment(const Model& m, const MeshStatus& s, int i) { return m.segment && i == s.transition; }

Mat4 bending(const Model& m, const MeshStatus& s, int i) {
  if (i != s.transition) return m.em.K;
  Mat4 K = Mat4::Zero();
  K.bottomRightCorner<2, 2>() = transition_stiffness(m.beam.EI, s.transition_free);
  return K;
}

}  // namespace

System::System(const Model& m) : M(m.dofs), D(m.dofs), K(m.dofs), f(m.dofs) {}

void assemble_mass(const Model& m, const MeshStatus& s, BandMatrix& M) {
  const int N = s.active_dofs, n = m.beam.elements;
  M.reset(N);
  if (N == 0) return;
  for (int i = first_element(s); i < n; ++i) {
    if (is_segment(m, s, i)) {
      const Mat2 Ms = free_segment_mass(m, s.transition_free);
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) M(a, b) += Ms(a, b);
    } else {
      M.add_block(row_of(s, i), m.em.M);
    }
  }
  M(N - 2, N - 2) += m.beam.end_mass;  // point mass, no rotary inertia
}

void assemble_bending(const Model& m, const MeshStatus& s, BandMatrix& K) {
  const int N = s.active_dofs, n = m.beam.elements;
  K.reset(N);
  for (int i = first_element(s); i < n && N > 0; ++i) K.add_block(row_of(s, i), bending(m, s, i));
}

namespace {

// What every element shares at one instant (docs/model.md section 4): terms the
// motion cannot have (no spin, no axial acceleration, consistent
// formulation) are skipped.
struct InstantTerms {
  Mat4 K_common;      // -theta_dot^2 M + 1/2 theta_dot^2 ka2 (+ paper: S_ddot C^T - S_dot^2 B) [N/m ...]
  Vec4 f_per_S;       // forcing per unit element position S_i [N/m ...]
  Vec4 f_fixed;       // forcing independent of S_i [N ...]
  Mat4 G;             // the paper's gyroscopic S_dot (C^T - C) [kg/s ...]
  bool tension;       // any axial force: the geometric stiffness is needed
  bool forced;        // f_per_S or f_fixed nonzero
  bool gyroscopic;    // G is added (paper, sliding)
};

InstantTerms instant_terms(const Model& m, const Kinematics& k, const AxialForce& axial) {
  const bool paper = m.formulation == Formulation::paper;
  const double c = paper ? 1.0 : 0.0;
  const ElementMatrices& em = m.em;
  const double w = k.theta_dot, w2 = w * w, wd = k.theta_ddot;
  const double Sd = k.L.qd, Sdd = k.L.qdd;
  // Gravity acts on the elastic coordinates only in the consistent model (paper's assumption 3).
  const double g_perp = paper ? 0.0 : k.g_perp;
  const bool spin = w != 0.0 || wd != 0.0;
  const bool convective = paper && (Sd != 0.0 || Sdd != 0.0);
  InstantTerms t;
  t.K_common = Mat4::Zero();
  if (spin) t.K_common += 0.5 * w2 * em.ka2 - w2 * em.M;
  if (convective) t.K_common += Sdd * em.C.transpose() - Sd * Sd * em.B;
  t.f_per_S = -wd * em.a + c * Sd * w * em.b;
  t.f_fixed = -wd * em.e - (k.a_perp + 2.0 * w * Sd - g_perp) * em.a + c * (Sd * w * em.d + Sd * k.v_perp * em.b);
  t.forced = t.f_per_S.squaredNorm() + t.f_fixed.squaredNorm() > 0.0;
  // The paper's gyroscopic term, on every element; the free segment's own
  // velocity coupling comes from free_segment() alone (adding G wherever D
  // was nonzero put the paper's term into the consistent model: issue 12).
  t.gyroscopic = convective && Sd != 0.0;
  t.G = Sd * (em.C.transpose() - em.C);
  t.tension = spin || axial.A != 0.0 || (!paper && axial.tip != 0.0);
  return t;
}

// Element i's rows: bending, geometric stiffness from its own inertia
// (ka1, ka2) and from the axial force `carried` through its outer end.
void add_element(const Model& m, const MeshStatus& s, const AxialForce& axial, const InstantTerms& t, int i,
                 double S_i, double carried, System& sys) {
  const ElementMatrices& em = m.em;
  const int r = row_of(s, i);
  Mat4 Ke = bending(m, s, i) + t.K_common;
  if (t.tension) Ke += (axial.w2 * S_i - axial.A) * em.ka1 + carried * em.Bn;
  sys.K.add_block(r, Ke);
  if (t.gyroscopic) sys.D.add_block(r, t.G);
  if (t.forced) {
    const Vec4 fe = S_i * t.f_per_S + t.f_fixed;
    for (int a = 0; a < 4; ++a)
      if (r + a >= 0) sys.f[r + a] += fe[a];
  }
}

void add_segment(const Model& m, const Kinematics& k, const MeshStatus& s, const AxialForce& axial, double carried,
                 System& sys) {
  const SegmentTerms seg = free_segment(m, k, s.transition_free, axial, carried);
  for (int a = 0; a < 2; ++a) {
    sys.f[a] += seg.f[a];
    for (int b = 0; b < 2; ++b) sys.K(a, b) += seg.K(a, b), sys.D(a, b) += seg.D(a, b);
  }
}

// The end mass's rows (docs/model.md section 4, eqs. 50-63).
void add_end_mass(const Model& m, const Kinematics& k, System& sys) {
  const double me = m.beam.end_mass;
  const bool paper = m.formulation == Formulation::paper;
  const double w = k.theta_dot, w2 = w * w, wd = k.theta_ddot, Sd = k.L.qd, Sdd = k.L.qdd;
  const double Se = k.S + m.beam.length;  // tip position x1 [m]
  const double g_perp = paper ? 0.0 : k.g_perp;
  const int N = sys.size(), iw = N - 2, is = N - 1;  // tip displacement and slope rows
  sys.K(iw, iw) += -me * w2;
  sys.f[iw] += -me * wd * Se - me * (k.a_perp + 2.0 * w * Sd) + me * g_perp;
  if (!paper) return;
  sys.has_D = sys.has_D || Sd != 0.0;
  sys.D(iw, is) += me * Sd;
  sys.K(iw, is) += me * Sdd;
  sys.D(is, iw) += -me * Sd;
  sys.K(is, is) += -me * Sd * Sd + me * (Se * w2 - Sdd - k.a_par) * (Se - m.hub.length);
  sys.f[is] += me * Se * Sd * w + me * Sd * k.v_perp;
}

}  // namespace

void assemble_dkf(const Model& m, const Kinematics& k, const MeshStatus& s, System& sys) {
  const int N = s.active_dofs;
  sys.K.reset(N);
  sys.D.reset(N);
  sys.f.head(N).setZero();
  if (N == 0) return;
  const AxialForce axial = axial_force(m, k);
  const InstantTerms t = instant_terms(m, k, axial);
  sys.has_D = t.gyroscopic || (m.segment && s.transition >= 0);
  // From the tip inward, summing the axial force each element passes on;
  // docs/model.md: the end mass's part is in the consistent K_g only.
  double carried = m.formulation == Formulation::paper ? 0.0 : axial.tip;
  for (int i = m.beam.elements - 1; i >= first_element(s); --i) {
    const double S_i = k.S + i * m.element_length;
    if (is_segment(m, s, i)) {
      add_segment(m, k, s, axial, carried, sys);  // the first element: nothing inboard needs its force
      continue;
    }
    add_element(m, s, axial, t, i, S_i, carried, sys);
    carried += axial.element(S_i, m.element_length);
  }
  if (m.beam.end_mass != 0.0) add_end_mass(m, k, sys);
}

AxialLoad exit_axial_load(const Model& m, const Kinematics& k) {
  AxialLoad a;
  const AxialForce axial = axial_force(m, k);
  const double L = k.L.q, exit = m.hub.length;
  a.tip_part = axial.tip;
  a.beam_part = axial.beam(exit);
  a.tension = a.tip_part + a.beam_part;
  // Euler loads of a cantilever: tip force pi^2 EI / (4 L^2), uniformly
  // distributed total 7.837 EI / L^2; Dunkerley combines the compressive parts.
  const double EI_L2 = m.beam.EI / (L * L);
  const double p_tip = 2.4674011002723395 * EI_L2, p_dist = 7.837 * EI_L2;
  a.buckling_ratio = std::max(0.0, -a.tip_part) / p_tip + std::max(0.0, -a.beam_part) / p_dist;
  const double compression = std::max(0.0, -a.tension);
  a.critical = a.buckling_ratio > 0.0 ? compression / a.buckling_ratio : p_tip;
  return a;
}

double bending_energy(const Model& m, const MeshStatus& s, const Eigen::VectorXd& q) {
  double E = 0.0;
  for (int i = first_element(s); i < m.beam.elements && s.active_dofs > 0; ++i) {
    const Vec4 qe = q.segment<4>(2 * i);
    E += 0.5 * qe.dot(bending(m, s, i) * qe);
  }
  return E;
}

double elastic_energy(const Model& m, const MeshStatus& s, const Eigen::VectorXd& q,
                      const Eigen::VectorXd& qd, double V) {
  const int n = m.beam.elements;
  if (s.active_dofs == 0) return 0.0;
  double E = 0.0;
  // Frozen entries of q, qd are zero, so element blocks can use global indices.
  for (int i = first_element(s); i < n; ++i) {
    const Vec4 qe = q.segment<4>(2 * i), ve = qd.segment<4>(2 * i);
    if (is_segment(m, s, i)) {
      E += free_segment_kinetic_energy(m, s.transition_free, qe.tail<2>(), ve.tail<2>(), V);
    } else {
      E += 0.5 * ve.dot(m.em.M * ve);
    }
    E += 0.5 * qe.dot(bending(m, s, i) * qe);
  }
  const double vt = qd[m.dofs - 2];
  return E + 0.5 * m.beam.end_mass * vt * vt;
}

}  // namespace slidelink
