#pragma once
// Assembly of the elastic equations on the active DOFs at one instant
// (docs/model.md section 4):  M qdd + D qd + K q = f.
// Time-varying coefficients are recombined from the precomputed element
// matrices; only the transition element's bending stiffness is rebuilt.

#include <Eigen/Core>

#include "core/band.hpp"
#include "core/kinematics.hpp"
#include "core/mesh.hpp"

namespace slidelink {

struct System {
  BandMatrix M;       // N x N mass [kg, kg m, kg m^2]
  BandMatrix D;       // N x N gyroscopic, skew (paper formulation only) [kg/s ...]
  BandMatrix K;       // N x N stiffness: bending + geometric + motion-induced [N/m ...]
  Eigen::VectorXd f;  // N (capacity 2(n+1)) generalized force [N, N m]
  bool has_D = false; // D is nonzero (lets integrators skip it)

  explicit System(const Model& m);
  int size() const { return M.size(); }
};

// Mass matrix for a mesh status; the free segment's part depends on its
// free length eps, so with it M varies inside a segment (Dynamics re-assembles it).
void assemble_mass(const Model& m, const MeshStatus& s, BandMatrix& M);

// D, K, f at the instant `k` (M untouched).
void assemble_dkf(const Model& m, const Kinematics& k, const MeshStatus& s, System& sys);

// Bending stiffness only (transition element included): statics, frequencies, energy.
void assemble_bending(const Model& m, const MeshStatus& s, BandMatrix& K);

// 1/2 q^T K_bending q over the free beam (q full size, frozen entries zero). [J]
double bending_energy(const Model& m, const MeshStatus& s, const Eigen::VectorXd& q);

// Axial force in the beam at the hub exit from the rigid motion (tension
// positive) and an estimate of how close it is to buckling.
struct AxialLoad {
  double tension = 0.0;        // total axial force at the exit [N]
  double tip_part = 0.0;       // carried from the end mass [N]
  double beam_part = 0.0;      // from the beam's own distributed inertia [N]
  double buckling_ratio = 0.0; // Dunkerley: compression / Euler load, summed over both parts (> 1: beyond buckling)
  double critical = 0.0;       // compressive load at which the ratio reaches 1 for this load mix [N]
};
AxialLoad exit_axial_load(const Model& m, const Kinematics& k);

// Elastic energy of the free part: 1/2 int rho (Du/Dt)^2 + 1/2 int EI u''^2,
// i.e. 1/2 qd^T M qd + 1/2 q^T K_bending q plus, on a free segment, its
// convective part (V = L', the sliding speed [m/s]). [J]
double elastic_energy(const Model& m, const MeshStatus& s, const Eigen::VectorXd& q,
                      const Eigen::VectorXd& qd, double V = 0.0);

}  // namespace slidelink
