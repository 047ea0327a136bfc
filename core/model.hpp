#pragma once
// The compiled, validated, immutable description of one simulation.
// Built once from a case file (core/load.hpp); everything derived from the
// case that stays fixed during the run (element matrices, mesh events) lives
// here so the step loop only recombines it.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/element.hpp"
#include "core/profile.hpp"

namespace slidelink {

enum class Formulation { paper, consistent };
// The transition element: the paper's (full-length mass, free-length
// stiffness) or the free segment of core/segment.hpp (consistent only).
enum class TransitionElement { full_length, free_segment };
// The FE mesh of core/ (the product) or the spectral Galerkin reference of
// core/spectral/ (physics.md section 7a), which shares no code with it.
enum class Discretisation { fe, spectral };
// cvode_* are provided by the optional sundials/ library (registered at start-up).
enum class Method { generalized_alpha, dopri5, cvode_bdf, cvode_adams, radau5, radau9 };
// How the Radau methods solve their stage equations: simplified Newton on the
// eigen-transformed blocks with the first node's change over the step taken
// in exactly (core/radau.cpp), falling back to the coupled system when it
// converges too slowly; the same without that correction (RADAU5's scheme
// as is, for measuring it); or always the coupled system, directly (reference).
enum class StageSolve { transformed, uncorrected, coupled };

const char* to_string(Formulation f);
const char* to_string(Method m);
const char* to_string(TransitionElement t);
const char* to_string(Discretisation d);

struct BeamDef {
  double length = 0.0;           // L_t [m]
  double mass_per_length = 0.0;  // rho [kg/m]
  double EI = 0.0;               // flexural rigidity [N m^2]
  int elements = 0;              // n equal elements over the whole beam
  double end_mass = 0.0;         // m_e at the tip [kg]
  // Default: free_segment with the consistent formulation, full_length with the paper's.
  TransitionElement transition = TransitionElement::full_length;
  Discretisation discretisation = Discretisation::fe;
  int modes = 24;                // spectral: basis functions in eta (docs/spectral.md)
};

struct HubDef {
  double length = 0.0;   // L_h: exit at x1 = L_h [m]
  double mass = 0.0;     // m_h [kg] (force-driven runs)
  double inertia = 0.0;  // J_h [kg m^2] (force-driven runs)
};

struct ArmDef {
  double shoulder_length = 0.0;   // ground joint -> hub-frame origin [m]
  double shoulder_mass = 0.0;     // [kg] (force-driven runs)
  double shoulder_inertia = 0.0;  // [kg m^2] (force-driven runs)
};

struct SolverDef {
  // Default chosen by bench/work_precision (README): radau9 reaches every
  // error level of the paper cases from 1e-3 to 1e-9 of peak with at most
  // 0.38x the CPU of the faster CVODE mode, and below 1e-5 with less than
  // radau5 (three exceptions, at most 1.15x).
  Method method = Method::radau9;
  double dt = 1e-3;        // generalized-alpha step; initial step hint of the adaptive methods [s]
  double rtol = 1e-6;      // relative tolerance of the adaptive methods
  double atol = 1e-9;      // absolute tolerance of the adaptive methods [m, rad]
  double rho_inf = 0.9;    // generalized-alpha spectral radius at h -> inf
  // A node counts as outside the hub only once it is this far past the exit:
  // keeps the transition stiffness EI/eps^3 finite at release. [m]
  double release_length = 0.0;  // 0 = default, 1e-3 * element length
  // Below this free length the transition element's outer node is handled
  // quasi-statically (massless, statically condensed): its stiffness
  // EI/eps^3 would otherwise carry a spurious stiff mode. 0 = off. [m]
  double quasi_static_length = -1.0;  // < 0 = default (0.05 l); applies while L does not grow
  // The same while the free length grows (a node just released). Shorter by
  // default, 0.1 quasi_static_length (0.005 l), chosen by bench/work_precision
  // on fig04 (ms to 1e-6 of peak, radau9): 0.05 l 11, 0.01 l 10, 0.005 l 6.6,
  // off 7.5, but off leaves a floor at 3e-9 of peak (the release mode, damped)
  // where 0.005 l reaches 1e-10; dopri5 and CVODE need 2x more CPU with it off.
  // Retracting, 0.05 l stays: without it radau9 needs 12x more. [m]
  double quasi_static_deploy_length = -1.0;  // < 0 = default
  StageSolve stage_solve = StageSolve::transformed;  // radau5 / radau9
  int stages = 5;                // spectral: Radau IIA stages (odd; order 2 stages - 1)
  double h_min = 1e-12;         // dopri5 step-size collapse threshold [s]
  long max_steps = 20'000'000;  // either method, whole run
};

struct Model {
  std::string name;
  std::string description;
  BeamDef beam;
  HubDef hub;
  ArmDef arm;
  Profile theta1, theta2, slide;  // slide is the free length L(t) [m]
  double initial_tip_deflection = 0.0;  // [m]
  Eigen::Vector2d gravity = Eigen::Vector2d::Zero();  // global (X, Y) [m/s^2]
  Formulation formulation = Formulation::consistent;
  double duration = 0.0;          // [s]
  double output_interval = 0.01;  // CSV row spacing [s]
  SolverDef solver;

  // Derived at compile time.
  double element_length = 0.0;   // l = L_t / n [m]
  double release_length = 0.0;   // resolved solver.release_length [m]
  double quasi_static_length = 0.0;  // resolved solver.quasi_static_length [m]
  double quasi_static_deploy_length = 0.0;  // resolved solver.quasi_static_deploy_length [m]
  int nodes = 0;                 // n + 1
  int dofs = 0;                  // 2 (n + 1)
  ElementMatrices em;            // one set: all elements are equal
  std::vector<double> mesh_events;  // sorted times in (0, duration) where a node's status changes [s]
  std::vector<double> profile_breaks;  // sorted times in (0, duration) where a joint's motion starts or stops [s]
  std::vector<double> segment_ends;    // both merged: where the run's segments end, duration excluded [s]
  bool segment = false;          // transition element is the free segment
  bool rotates = false;          // theta1 or theta2 moves
  bool has_gravity = false;      // nonzero gravity
};

// Fills the derived members; throws std::invalid_argument on a bad model.
void compile(Model& m);

// Position of node j (0-based) past the hub exit, S_j - L_h, for free length L. [m]
inline double node_past_exit(const Model& m, int j, double L) {
  return L - m.beam.length + j * m.element_length;
}

}  // namespace slidelink
