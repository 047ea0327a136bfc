#include "core/spectral/galerkin.hpp"

#include <Eigen/Cholesky>

namespace slidelink::spectral {

void assemble(const Model& m, const BasisIntegrals& B, const Kinematics& k, System& s) {
  const double rho = m.beam.mass_per_length, EI = m.beam.EI, me = m.beam.end_mass, Lh = m.hub.length;
  const double L = k.L.q, V = k.L.qd, Vd = k.L.qdd;
  const double w = k.theta_dot, w2 = w * w, wd = k.theta_ddot;
  const double A = Vd + k.a_par - k.g_par;  // axial acceleration less gravity [m/s^2]
  const double T_tip = me * (w2 * (Lh + L) - A);
  const double rL = rho * L;

  s.M.noalias() = rL * B.M0;
  s.M.noalias() += me * B.tip * B.tip.transpose();
  s.D.noalias() = (rho * V) * (B.M0 + B.G - B.G.transpose());
  s.K.noalias() = (-w2) * s.M;
  s.K.diagonal().array() += EI / (L * L * L);
  s.K.noalias() += (rho * Vd) * B.G;
  s.K.noalias() += (-rho * V * V / L) * B.H;
  s.K.noalias() += (T_tip / L) * B.B0;
  s.K.noalias() += (rho * (w2 * Lh - A)) * B.B1;
  s.K.noalias() += (0.5 * rL * w2) * B.B2;
  const double lateral = k.a_perp + 2.0 * w * V - k.g_perp;  // [m/s^2]
  s.f.noalias() = (-rL * (lateral + wd * Lh)) * B.p;
  s.f.noalias() += (-rL * wd * L) * B.r;
  s.f.noalias() += (-me * (lateral + wd * (Lh + L))) * B.tip;
}

void initial_state(const Model& m, const BasisIntegrals& B, Eigen::VectorXd& a, Eigen::VectorXd& ad) {
  // Bending stiffness EI/L^3 I against a tip load P t: a is proportional to t.
  const double tip2 = B.tip.squaredNorm();
  a = B.tip * (m.initial_tip_deflection / tip2);
  const Kinematics k = arm_kinematics(m, 0.0);
  const double rho = m.beam.mass_per_length;
  const Eigen::MatrixXd M = rho * k.L.q * B.M0 + m.beam.end_mass * B.tip * B.tip.transpose();
  ad = M.llt().solve(-rho * k.L.qd * (B.G * a));
}

double elastic_energy(const Model& m, const BasisIntegrals& B, const Eigen::VectorXd& a,
                      const Eigen::VectorXd& ad, double L, double V) {
  const double rho = m.beam.mass_per_length, beta = V / L;
  const double kin = ad.dot(B.M0 * ad) + 2.0 * beta * ad.dot(B.G * a) + beta * beta * a.dot(B.H * a);
  const double vt = B.tip.dot(ad);
  return 0.5 * rho * L * kin + 0.5 * m.beam.EI / (L * L * L) * a.squaredNorm() +
         0.5 * m.beam.end_mass * vt * vt;
}

}  // namespace slidelink::spectral
