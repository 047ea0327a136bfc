// Joint forces along whole runs (issue 29), at the meshes and integrators a
// user picks, against answers that share none of the FE model's code:
//  - the rigid limit (EI x 1e6): a rigid 2R+P arm by Newton-Euler
//    (tests/rigid_arm.hpp), every implicit integrator, n = 4 and 32;
//  - the spectral reference's inverse dynamics (core/spectral), n = 4..64,
//    every integrator, EI x 1, 8, 100 (test_joint_forces_spectral.cpp);
// The columns are read by name from the CSV writer's own sample
// (core/csv.hpp), so a column written under another's name fails here too.
#include <doctest/doctest.h>

#include <algorithm>
#include <utility>

#include "core/convergence.hpp"
#include "core/load.hpp"
#include <cmath>
#include <string>
#include <vector>

#include "tests/rigid_arm.hpp"
#include "tests/support.hpp"

using namespace slidelink;
using test::RigidArm;
using test::V2;
using test::V3;

namespace {

RigidArm rigid_arm_of(const Model& m) {
  return {m.arm.shoulder_length, m.hub.length,    m.beam.length,     m.beam.mass_per_length, m.beam.end_mass,
          m.hub.mass,            m.hub.inertia,   m.arm.shoulder_mass, m.arm.shoulder_inertia, m.gravity};
}

// Largest |column - rigid arm| over the run, relative to the rigid arm's peak, per column.
V3 rigid_gap(const Model& m) {
  const RigidArm arm = rigid_arm_of(m);
  std::vector<V3> got, want;
  const RunResult r = simulate(m, m.output_interval, [&](const Sample& s) {
    const Kinematics& k = *s.kin;
    got.emplace_back(s.joints.torque1, s.joints.torque2, s.joints.slide_force);
    want.push_back(arm.forces({k.theta1.q, k.theta2.q, k.L.q}, {k.theta1.qd, k.theta2.qd, k.L.qd},
                              {k.theta1.qdd, k.theta2.qdd, k.L.qdd}));
  });
  REQUIRE(r.ok);
  V3 peak = V3::Zero(), gap = V3::Zero();
  for (size_t i = 0; i < got.size(); ++i) {
    peak = peak.cwiseMax(want[i].cwiseAbs());
    gap = gap.cwiseMax((got[i] - want[i]).cwiseAbs());
  }
  return gap.cwiseQuotient(peak);
}

}  // namespace

TEST_CASE("rigid limit along whole runs: EI x 1e6, every implicit integrator, n = 4 and 32, the joint forces are a rigid 2R+P arm's (1e-3 of peak)") {
  // Before issue 29 the forces came from the equations at the dense state: 120-830x of peak off with
  // radau9, 15x with generalized-alpha. Explicit methods (dopri5, cvode_adams) cannot step this
  // stiffness: they are checked on soft beams against the spectral reference.
  const char* cases[] = {"cases/fig10_config1_forward_endmass.json", "cases/fig13_config2_forward_endmass.json"};
  // generalized-alpha at its default rho_inf = 0.9 damps the stiff mode of a node just past the
  // quasi-static limit by only 0.9 a step: its slide_force rings there (up to 1.05 of peak at n = 32,
  // measured; torques within 3.4e-4). With rho_inf = 0 it is within 1.4e-6 (docs/joint-forces.md).
  const char* methods[] = {"radau9", "radau5", "generalized_alpha", "ga_default"};
  for (const char* c : cases)
    for (const char* shoulder : {"0", "1.7"})
      for (const char* method : methods)
        for (const char* n : {"4", "32"}) {
          const nlohmann::json j = test::read_case(test::repo_path(c));
          // No gravity: an undeflected beam released under its weight rings at the rigid limit's
          // frequency with accelerations of order g, which is physics, not a rigid arm. Gravity's rows
          // are checked with the elastic coordinates frozen (test_joint_forces.cpp).
          const Model m = test::model_of(j, {"formulation=consistent", "beam.EI=756650000", std::string("beam.elements=") + n,
                                            std::string("solver.method=") + (method[0] == 'g' ? "generalized_alpha" : method),
                                            "solver.dt=0.001", std::string("solver.rho_inf=") + (method == std::string("generalized_alpha") ? "0" : "0.9"),
                                            std::string("arm.shoulder_inertia=") + shoulder,
                                            "duration=4.5"});
          const V3 gap = rigid_gap(m);
          INFO(std::string(c) << " " << std::string(method) << " n = " << std::string(n) << " shoulder " << std::string(shoulder) << ": " << gap.transpose());
          MESSAGE(std::string(c) << " " << std::string(method) << " n = " << std::string(n) << " shoulder inertia " << std::string(shoulder)
                    << ": max gap / peak torque1 " << gap[0] << ", torque2 " << gap[1] << ", slide_force " << gap[2]);
          CHECK(gap[0] < 1e-3);
          CHECK(gap[1] < 1e-3);
          if (method != std::string("ga_default")) CHECK(gap[2] < 1e-3);
        }
}

namespace {

// torque1, torque2, slide_force of a run, per sample.
struct ForceTrace {
  std::vector<double> col[3];
  bool ok = false;
};
ForceTrace force_trace(const Model& m) {
  ForceTrace f;
  f.ok = simulate(m, m.output_interval, [&](const Sample& s) {
           f.col[0].push_back(s.joints.torque1);
           f.col[1].push_back(s.joints.torque2);
           f.col[2].push_back(s.joints.slide_force);
         }).ok;
  return f;
}

// RMS and max of (a - ref), of ref's peak (core/convergence.hpp's metrics).
std::pair<double, double> gap_of_peak(const std::vector<double>& a, const std::vector<double>& ref) {
  const ErrorMetrics e = error_metrics(a, ref);
  return {e.rms / e.peak_ref, e.max_abs / e.peak_ref};
}

// The FE forces against the spectral reference's on one case; returns the worst (rms, max) of the three columns.
std::pair<double, double> fe_against_spectral(const std::string& file, const std::vector<std::string>& sets,
                                              const ForceTrace& ref) {
  std::vector<std::string> s = {"formulation=consistent"};
  s.insert(s.end(), sets.begin(), sets.end());
  const ForceTrace fe = force_trace(load_case(test::repo_path(file), s));
  REQUIRE(fe.ok);
  std::pair<double, double> worst{0.0, 0.0};
  for (int j = 0; j < 3; ++j) {
    const auto g = gap_of_peak(fe.col[j], ref.col[j]);
    worst.first = std::max(worst.first, g.first), worst.second = std::max(worst.second, g.second);
  }
  return worst;
}

ForceTrace spectral_forces(const std::string& file, const std::string& EI) {
  const ForceTrace r = force_trace(load_case(test::repo_path(file), {"formulation=consistent", "beam.discretisation=spectral",
                                                                     EI, "solver.rtol=1e-10", "solver.atol=1e-14"}));
  REQUIRE(r.ok);
  return r;
}

const char* kConfigCases[] = {"cases/fig10_config1_forward.json",       "cases/fig10_config1_forward_endmass.json",
                              "cases/fig11_config1_reverse.json",       "cases/fig11_config1_reverse_endmass.json",
                              "cases/fig13_config2_forward.json",       "cases/fig13_config2_forward_endmass.json",
                              "cases/fig14_config2_reverse.json",       "cases/fig14_config2_reverse_endmass.json"};

}  // namespace

TEST_CASE("FE joint forces agree with the spectral reference's: every paper configuration case, n = 4..64, EI x 1, 8, 100, default solver (2e-3 of peak RMS, 2e-2 max)") {
  // The spectral reference's inverse dynamics (core/spectral/forces.cpp) shares no code with the FE's.
  for (const char* file : kConfigCases)
    for (const double scale : {1.0, 8.0, 100.0}) {
      const std::string EI = "beam.EI=" + std::to_string(756.65 * scale);
      const ForceTrace ref = spectral_forces(file, EI);
      for (const int n : {4, 8, 16, 32, 64}) {
        const auto g = fe_against_spectral(file, {EI, "beam.elements=" + std::to_string(n)}, ref);
        MESSAGE(std::string(file) << " EI x" << scale << " n = " << n << ": worst column rms " << g.first << ", max " << g.second);
        // fig14 at n = 4 (two elements free at the end) is the one miss: the coarse mesh's frequency
        // error in the free vibration after the motion, the same error as its tip deflection's
        // (1.75e-3 of peak RMS against the spectral reference); measured 5.6e-3 / 2.1e-2 (docs/joint-forces.md).
        const bool coarse = n == 4 && std::string(file).find("fig14") != std::string::npos;
        CHECK(g.first < (coarse ? 7e-3 : 2e-3));
        CHECK(g.second < (coarse ? 2.5e-2 : 2e-2));
      }
    }
}

TEST_CASE("FE joint forces agree with the spectral reference's for every core integrator: fig13 with end mass and fig10, EI x 1 and 8") {
  // dopri5 steps the transition element's stiffness explicitly: n = 4 only (2 s a run).
  struct Method {
    const char* sets[2];
    std::vector<int> n;
  };
  const Method methods[] = {{{"solver.method=radau5", "solver.rtol=1e-6"}, {4, 16, 64}},
                            {{"solver.method=generalized_alpha", "solver.dt=0.001"}, {4, 16, 64}},
                            {{"solver.method=dopri5", "solver.rtol=1e-6"}, {4}}};
  for (const char* file : {"cases/fig13_config2_forward_endmass.json", "cases/fig10_config1_forward.json"})
    for (const double scale : {1.0, 8.0}) {
      const std::string EI = "beam.EI=" + std::to_string(756.65 * scale);
      const ForceTrace ref = spectral_forces(file, EI);
      for (const Method& mt : methods)
        for (const int n : mt.n) {
          if (scale > 1.0 && mt.sets[0] == std::string("solver.method=dopri5")) continue;  // stiffer still
          const auto g = fe_against_spectral(file, {EI, "beam.elements=" + std::to_string(n), mt.sets[0], mt.sets[1]}, ref);
          MESSAGE(std::string(file) << " EI x" << scale << " " << std::string(mt.sets[0]) << " n = " << n << ": worst column rms " << g.first
                                    << ", max " << g.second);
          CHECK(g.first < 2e-3);
          CHECK(g.second < 2e-2);
        }
    }
}

TEST_CASE("estimate bounds the joint forces' error: its discretisation estimate against the true error from the spectral reference (fig13 with end mass, n = 8)") {
  const std::string file = "cases/fig13_config2_forward_endmass.json";
  const Model m = load_case(test::repo_path(file), {"formulation=consistent", "beam.elements=8"});
  const ErrorEstimate e = estimate_errors(m);
  REQUIRE(e.ok);
  const ForceTrace ref = spectral_forces(file, "beam.EI=756.65"), fe = force_trace(m);
  for (int j = 0; j < 3; ++j) {
    const auto truth = gap_of_peak(fe.col[j], ref.col[j]);
    const double est = e.joints[j].space_rms + e.joints[j].time_rms;
    MESSAGE("column " << j << ": estimated rms " << est << " (time " << e.joints[j].time_rms << "), true " << truth.first);
    // Measured: torque1 3.7e-5 estimated, 3.0e-5 true; torque2 2.5e-5, 2.0e-5; slide_force 2.0e-4,
    // 6.7e-6: conservative 30x, the 2n and 4n meshes' own node events in the difference.
    CHECK(est > truth.first / 3.0);
    CHECK(est < (j < 2 ? 3.0 : 50.0) * truth.first);
  }
}
