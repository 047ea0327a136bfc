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

void assemble_dkf(const Model& m, const Kinematics& k, const MeshStatus& s, System& sys) {
  const int N = s.active_dofs, n = m.beam.elements;
  const bool paper = m.formulation == Formulation::paper;
  const double c = paper ? 1.0 : 0.0;
  const ElementMatrices& em = m.em;
  const double l = m.element_length, rho = m.beam.mass_per_length, me = m.beam.end_mass;

  const double w = k.theta_dot, w2 = w * w, wd = k.theta_ddot;
  const double Sd = k.L.qd, Sdd = k.L.qdd;
  // Gravity acts on the elastic coordinates only in the consistent model (paper's assumption 3).
  const double g_par = paper ? 0.0 : k.g_par, g_perp = paper ? 0.0 : k.g_perp;
  const double A = Sdd + k.a_par - g_par;  // axial acceleration less gravity [m/s^2]
  const double Se = k.S + m.beam.length;   // tip position x1 [m]

  sys.K.reset(N);
  sys.D.reset(N);
  sys.f.head(N).setZero();
  if (N == 0) return;

  // Parts shared by every element at this instant; terms the motion cannot
  // have (no spin, no axial acceleration, consistent formulation) are skipped.
  const bool spin = w != 0.0 || wd != 0.0;
  const bool axial = spin || A != 0.0;
  const bool convective = paper && (Sd != 0.0 || Sdd != 0.0);
  Mat4 K_common = Mat4::Zero();
  if (spin) K_common += 0.5 * w2 * em.ka2 - w2 * em.M;
  if (convective) K_common += Sdd * em.C.transpose() - Sd * Sd * em.B;
  const Vec4 f1 = -wd * em.a + c * Sd * w * em.b;  // times S_i
  const Vec4 f0 = -wd * em.e - (k.a_perp + 2.0 * w * Sd - g_perp) * em.a +
                  c * (Sd * w * em.d + Sd * k.v_perp * em.b);
  const bool forced = f1.squaredNorm() + f0.squaredNorm() > 0.0;
  // The paper's gyroscopic term, on every element; the free segment's own
  // velocity coupling is added by free_segment() alone. (Adding G wherever
  // D was nonzero put the paper's term into the consistent model whenever a
  // free segment was present: issue 12, 0.56% of peak on fig04 at any n.)
  const bool gyroscopic = convective && Sd != 0.0;
  const Mat4 G = Sd * (em.C.transpose() - em.C);
  sys.has_D = gyroscopic || (m.segment && s.transition >= 0);

  // Axial force carried through element i from everything outboard of it.
  double T = paper ? 0.0 : me * (w2 * Se - A);
  const bool tension = axial || T != 0.0;
  for (int i = n - 1; i >= first_element(s); --i) {
    const double Si = k.S + i * l;
    const int r = row_of(s, i);
    if (is_segment(m, s, i)) {
      const SegmentTerms seg = free_segment(m, k, s.transition_free, T);
      for (int a = 0; a < 2; ++a) {
        sys.f[a] += seg.f[a];
        for (int b = 0; b < 2; ++b) sys.K(a, b) += seg.K(a, b), sys.D(a, b) += seg.D(a, b);
      }
      continue;  // first element: nothing inboard needs its tension
    }
    Mat4 Ke = bending(m, s, i) + K_common;
    if (tension) Ke += (w2 * Si - A) * em.ka1 + T * em.Bn;
    sys.K.add_block(r, Ke);
    if (gyroscopic) sys.D.add_block(r, G);
    if (forced) {
      const Vec4 fe = Si * f1 + f0;
      for (int a = 0; a < 4; ++a)
        if (r + a >= 0) sys.f[r + a] += fe[a];
    }
    T += rho * l * (w2 * (Si + 0.5 * l) - A);
  }

  if (me == 0.0) return;
  const int iw = N - 2, is = N - 1;  // tip displacement and slope rows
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

AxialLoad exit_axial_load(const Model& m, const Kinematics& k) {
  AxialLoad a;
  const double w2 = k.theta_dot * k.theta_dot;
  const bool paper = m.formulation == Formulation::paper;
  const double A = k.L.qdd + k.a_par - (paper ? 0.0 : k.g_par);
  const double L = k.L.q, Lh = m.hub.length, Se = Lh + L;
  a.tip_part = m.beam.end_mass * (w2 * Se - A);
  a.beam_part = m.beam.mass_per_length * (0.5 * w2 * (Se * Se - Lh * Lh) - A * L);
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
