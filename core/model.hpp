#pragma once
// The compiled, validated, immutable description of one simulation.
// Built once from a case file (core/load.hpp).

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/element.hpp"
#include "core/drive.hpp"
#include "core/profile.hpp"

namespace slidelink {

enum class Formulation { paper, consistent };
// The transition element: the paper's (full-length mass, free-length
// stiffness) or the free segment of core/segment.hpp (consistent only).
enum class TransitionElement { full_length, free_segment };
// The FE mesh of core/ (the product) or the spectral Galerkin reference of
// core/spectral/ (docs/model.md section 7a), which shares no code with it.
enum class Discretisation { fe, spectral };
// cvode_* are provided by the optional sundials/ library (registered at start-up).
enum class Method { generalized_alpha, dopri5, cvode_bdf, cvode_adams, radau5, radau9 };
// How the Radau methods solve their stage equations: simplified Newton on the
// eigen-transformed blocks with the first node's change over the step taken
// in exactly (core/radau.cpp), falling back to the coupled system when it
// converges too slowly; the same without that correction (RADAU5's scheme
// as is, for measuring it); or always the coupled system, directly (reference).
enum class StageSolve { transformed, uncorrected, coupled };

// The names the case file uses for each enum: the one table both the loader
// and to_string read.
template <class E>
struct EnumName {
  const char* name;
  E value;
};
inline constexpr EnumName<Formulation> kFormulationNames[] = {{"paper", Formulation::paper},
                                                              {"consistent", Formulation::consistent}};
inline constexpr EnumName<TransitionElement> kTransitionNames[] = {
    {"full_length", TransitionElement::full_length}, {"free_segment", TransitionElement::free_segment}};
inline constexpr EnumName<Discretisation> kDiscretisationNames[] = {{"fe", Discretisation::fe},
                                                                    {"spectral", Discretisation::spectral}};
inline constexpr EnumName<Method> kMethodNames[] = {
    {"generalized_alpha", Method::generalized_alpha}, {"dopri5", Method::dopri5},
    {"cvode_bdf", Method::cvode_bdf},                 {"cvode_adams", Method::cvode_adams},
    {"radau5", Method::radau5},                       {"radau9", Method::radau9}};
inline constexpr EnumName<StageSolve> kStageSolveNames[] = {{"transformed", StageSolve::transformed},
                                                            {"uncorrected", StageSolve::uncorrected},
                                                            {"coupled", StageSolve::coupled}};

const char* to_string(Formulation f);
const char* to_string(Method m);
const char* to_string(TransitionElement t);
const char* to_string(Discretisation d);
const char* to_string(StageSolve s);

struct BeamDef {
  double length = 0.0;           // L_t [m]
  double mass_per_length = 0.0;  // rho [kg/m]
  double EI = 0.0;               // flexural rigidity [N m^2]
  int elements = 0;              // n equal elements over the whole beam
  double end_mass = 0.0;         // m_e at the tip [kg]
  // The loader picks free_segment with the consistent formulation (the
  // default one), full_length with the paper's.
  TransitionElement transition = TransitionElement::free_segment;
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

// Solver settings as the run uses them: the loader resolves every default
// that depends on the mesh (docs/case-format.md gives the case file's sentinels).
struct SolverDef {
  Method method = Method::radau9;  // default chosen by bench/work_precision (docs/performance-notes.md)
  double dt = 1e-3;        // generalized-alpha step; initial step hint of the adaptive methods [s]
  double rtol = 1e-6;      // relative tolerance of the adaptive methods
  double atol = 1e-9;      // absolute tolerance of the adaptive methods [m, rad]
  double rho_inf = 0.9;    // generalized-alpha spectral radius at h -> inf
  // A node counts as outside the hub only once it is this far past the exit:
  // keeps the transition stiffness EI/eps^3 finite at release. [m]
  double release_length = 0.0;
  // Below this free length the transition element's outer node is handled
  // quasi-statically (massless, statically condensed): its stiffness
  // EI/eps^3 would otherwise carry a spurious stiff mode. 0 = off. Applies
  // while L does not grow. [m]
  double quasi_static_length = 0.0;
  // The same while the free length grows (a node just released); shorter by
  // default, for the reasons measured in docs/performance-notes.md. [m]
  double quasi_static_deploy_length = 0.0;
  StageSolve stage_solve = StageSolve::transformed;  // radau5 / radau9
  int stages = 5;                // spectral: Radau IIA stages (odd; order 2 stages - 1)
  double h_min = 1e-12;         // dopri5 step-size collapse threshold [s]
  long max_steps = 20'000'000;  // accepted + rejected steps, any method, whole run
  // Solve the elastic rows as the coupled path does (Newton on the stage
  // residuals, the bordered iteration matrix) even with every joint
  // prescribed: an independent check of that path, and slower.
  bool coupled = false;
};

// What a case says, validated and with its defaults resolved (core/load.cpp
// builds it). Immutable: a variant is a new case, loaded with overrides.
struct CaseDef {
  const std::string name;
  const std::string description;
  const Formulation formulation = Formulation::consistent;
  const BeamDef beam;
  const HubDef hub;
  const ArmDef arm;
  // slide is the free length L(t) [m]. A free joint's profile is its initial
  // condition only: constant_rate from `start` at `rate`.
  const Profile theta1, theta2, slide;
  const JointDrives drives;  // theta1, theta2, slide: prescribed or free under a force
  const double initial_tip_deflection = 0.0;  // [m]
  const Eigen::Vector2d gravity = Eigen::Vector2d::Zero();  // global (X, Y) [m/s^2]
  const double duration = 0.0;          // [s]
  const double output_interval = 0.01;  // CSV row spacing [s]
  const SolverDef solver;
  // The case's JSON, overrides applied: a variant reloads it (core/load.hpp vary()).
  const std::shared_ptr<const nlohmann::json> source;
};

// The compiled model: the case plus everything derived from it that stays
// fixed during the run (element matrices, mesh events), so the step loop only
// recombines it. Members are initialised in declaration order, each from the
// ones above it.
struct Model : CaseDef {
  explicit Model(CaseDef c);  // c must be valid (the loader's job): asserts only

  const double element_length;  // l = L_t / n [m]
  const int nodes;              // n + 1
  const int dofs;               // 2 (n + 1)
  const ElementMatrices em;     // one set: all elements are equal
  const bool segment;           // transition element is the free segment
  const bool rotates;           // theta1 or theta2 moves (or may: free)
  const int free_joints;        // joints driven by a force (0: kinematically driven)
  const std::array<int, 3> free_index;  // their indices (0 theta1, 1 theta2, 2 slide), first free_joints used
  // Integrated by the coupled (Newton) path: a free joint, or solver.coupled
  // asking for it with every joint prescribed (the second path of a test).
  const bool coupled;
  const std::vector<double> mesh_events;     // sorted times in (0, duration) where a node's status changes [s]
  const std::vector<double> profile_breaks;  // sorted times in (0, duration) where a joint's motion starts or stops [s]
  const std::vector<double> segment_ends;    // both merged: where the run's segments end, duration excluded [s]
};

// Position of node j (0-based) past the hub exit, S_j - L_h, for free length L. [m]
inline double node_past_exit(const Model& m, int j, double L) {
  return L - m.beam.length + j * m.element_length;
}

// The node-status rule (docs/model.md section 2): node j is free, not frozen in
// the hub, once it is more than solver.release_length past the exit.
inline bool node_free(const Model& m, int j, double L) {
  return node_past_exit(m, j, L) > m.solver.release_length;
}

}  // namespace slidelink
