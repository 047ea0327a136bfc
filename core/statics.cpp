#include "core/statics.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <stdexcept>

#include "core/assemble.hpp"

namespace slidelink {

Eigen::VectorXd static_tip_load(const Model& m, const MeshStatus& s, double P) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.dofs);
  const int N = s.active_dofs;
  if (N == 0 || P == 0.0) return q;
  BandMatrix K(m.dofs);
  assemble_bending(m, s, K);
  if (!K.factor()) throw std::runtime_error("static analysis: singular bending stiffness");
  Eigen::VectorXd x = Eigen::VectorXd::Zero(N);
  x[N - 2] = P;
  K.solve(x.data());
  q.segment(s.dof_offset, N) = x;
  return q;
}

Eigen::VectorXd natural_frequencies(const Model& m, double L, int count, const Kinematics* k) {
  const MeshStatus s = mesh_status(m, L);
  const int N = s.active_dofs;
  if (N == 0) return Eigen::VectorXd();
  System sys(m);
  assemble_mass(m, s, sys.M);
  Eigen::MatrixXd K;
  if (k) {
    assemble_dkf(m, *k, s, sys);
    K = sys.K.dense();
    K = 0.5 * (K + K.transpose()).eval();
  } else {
    assemble_bending(m, s, sys.K);
    K = sys.K.dense();
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K, sys.M.dense());
  const Eigen::VectorXd lam = es.eigenvalues();  // ascending
  const int c = std::min<int>(count, static_cast<int>(lam.size()));
  Eigen::VectorXd w(c);
  for (int i = 0; i < c; ++i) w[i] = std::sqrt(std::max(lam[i], 0.0));
  return w;
}

}  // namespace slidelink
