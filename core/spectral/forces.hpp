#pragma once
// The spectral reference's inverse dynamics (issue 29): torque1, torque2,
// slide_force and the energy of a prescribed manoeuvre, from the Galerkin
// amplitudes a, a', a'' (docs/spectral.md, "Joint forces"). Shares no code
// with core/joint_forces.cpp, so the FE forces have an independent check:
// - the position of every material point r(s; theta1, theta2, L, a) is built
//   in the global frame from its own definition (docs/coupled-dynamics.md
//   section 2), with the shortening delta = (1 / 2L) int_0^eta (phi'.a)^2;
// - its acceleration and its partials along theta1, theta2 and L (at fixed
//   a and material point s) by forward-mode jets, nothing differenced;
// - Kane's form Q_j = int dr/dp_j . (r'' - g) dm + dV_bending/dp_j (+ hub,
//   shoulder), and T + V, both truncated at second order in a by evaluating
//   them at a scaled by epsilon = -2..2 and keeping the polynomial's
//   coefficients of order 0, 1, 2 (the model's Lagrangian is second order).

#include <Eigen/Core>
#include <vector>

#include "core/joint_forces.hpp"
#include "core/model.hpp"
#include "core/spectral/basis.hpp"

namespace slidelink::spectral {

struct ForceSample {
  JointForces joints;   // [N m, N m, N]
  double energy = 0.0;  // T + V of the whole system, second order in a [J]
};

class JointForceEvaluator {
 public:
  // Tables of the basis at the quadrature points, built once (allocates).
  JointForceEvaluator(const Model& m, int P);

  // At time t, the joints from their profiles; a, ad, add of size P. No allocation.
  ForceSample at(double t, const Eigen::VectorXd& a, const Eigen::VectorXd& ad, const Eigen::VectorXd& add);
  // At given joint values and rates (theta1, theta2 [rad], L [m]).
  ForceSample at(const JointValue& theta1, const JointValue& theta2, const JointValue& L, const Eigen::VectorXd& a,
                 const Eigen::VectorXd& ad, const Eigen::VectorXd& add);

 private:
  const Model& m_;
  int P_;
  Quadrature out_, hub_;            // along eta (the free part), along s (the part inside the hub)
  int n_o_ = 0, n_z_ = 0;           // outer points (+1 row for the tip), the shortening's nodes
  Eigen::MatrixXd phi_, d1_, d2_;   // (n_o_ + 1) x P: phi, phi', phi'' at the outer points and the tip
  Eigen::MatrixXd zd1_;             // n_z_ x P: phi' at the shortening's nodes
  Eigen::MatrixXd W_;               // (n_o_ + 1) x n_z_: int_0^eta of the interpolant on those nodes
  Eigen::MatrixXd A_;               // P x 3: [a, a', a'']
  Eigen::MatrixXd U0_, U1_, U2_;    // (n_o_ + 1) x 3: phi.A, phi'.A, phi''.A
  Eigen::MatrixXd Z_, g_, G_;       // n_z_ x 3: phi'.A; (phi'.a)^2 and its rates; (n_o_ + 1) x 3: their integrals
};

}  // namespace slidelink::spectral
