// The spectral reference's inverse dynamics (core/spectral/forces.hpp, issue
// 29): the rigid limit against a rigid 2R+P arm written out here, the FE
// model's torque1, torque2, slide_force against it, and its own power balance.
#include <doctest/doctest.h>

#include <cmath>

#include "core/convergence.hpp"
#include "core/profile.hpp"
#include "core/spectral/basis.hpp"
#include "core/spectral/forces.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace slidelink::test {
long allocation_count();  // tests/alloc_counter.cpp
}

namespace {

// The columns a run reports, per sample.
struct Columns {
  std::vector<double> t, torque1, torque2, slide, energy, work, tip;
  RunResult result;
  const std::vector<double>& col(int j) const { return j == 0 ? torque1 : j == 1 ? torque2 : slide; }
};
Columns run_columns(const Model& m, double interval) {
  Columns c;
  c.result = simulate(m, interval, [&](const Sample& s) {
    c.t.push_back(s.t);
    c.torque1.push_back(s.joints.torque1);
    c.torque2.push_back(s.joints.torque2);
    c.slide.push_back(s.joints.slide_force);
    c.energy.push_back(s.energy);
    c.work.push_back(s.joint_work);
    c.tip.push_back(s.tip_deflection);
  });
  return c;
}

// A rigid 2R+P arm (a = 0): the rod of length L_t and the end mass along e1
// from x1 = S, the hub (m_h, J_h) at o, the shoulder (J_s, m_s at o / 2).
// Lagrange's equations with the rod's moments of mass about o along e1,
// M_b = int dm, m1 = int x1 dm, m2 = int x1^2 dm, in closed form.
struct Rigid {
  double torque1, torque2, slide, energy;
};
Rigid rigid_arm(const Model& m, const JointValue& t1, const JointValue& t2, const JointValue& L) {
  using V = Eigen::Vector2d;
  const double rho = m.beam.mass_per_length, Lt = m.beam.length, me = m.beam.end_mass, ls = m.arm.shoulder_length;
  const double c1 = std::cos(t1.q), s1 = std::sin(t1.q), th = t1.q + t2.q, w = t1.qd + t2.qd, wd = t1.qdd + t2.qdd;
  const V g = m.gravity, e1(std::cos(th), std::sin(th)), e2(-std::sin(th), std::cos(th)), do1 = ls * V(-s1, c1);
  const V o = ls * V(c1, s1), od = t1.qd * do1, odd = t1.qdd * do1 - t1.qd * t1.qd * o;
  const double S = m.hub.length + L.q - Lt, Se = S + Lt;
  const double Mb = rho * Lt + me, m1 = rho * (Se * Se - S * S) / 2 + me * Se,
               m2 = rho * (Se * Se * Se - S * S * S) / 3 + me * Se * Se;
  // int (r'' - g) dm, r'' = o'' + L'' e1 + 2 L' w e2 + x1 (w' e2 - w^2 e1).
  const V F = Mb * (odd - g) + Mb * L.qdd * e1 + 2 * Mb * L.qd * w * e2 + m1 * (wd * e2 - w * w * e1);
  Rigid r;
  r.slide = e1.dot(F);
  r.torque2 = m1 * e2.dot(odd - g) + 2 * m1 * L.qd * w + m2 * wd + m.hub.inertia * wd;
  r.torque1 = r.torque2 + do1.dot(F + m.hub.mass * (odd - g)) + m.arm.shoulder_inertia * t1.qdd -
              0.5 * m.arm.shoulder_mass * g.dot(do1);
  const V vb = od + L.qd * e1;  // r' = vb + x1 w e2
  const double T = 0.5 * Mb * vb.squaredNorm() + m1 * w * vb.dot(e2) + 0.5 * m2 * w * w +
                   0.5 * m.hub.mass * od.squaredNorm() + 0.5 * m.hub.inertia * w * w +
                   0.5 * m.arm.shoulder_inertia * t1.qd * t1.qd;
  r.energy = T - g.dot(Mb * o + m1 * e1) - m.hub.mass * g.dot(o) - 0.5 * m.arm.shoulder_mass * g.dot(o);
  return r;
}

// fig13 with end mass, with gravity g, shoulder inertia and shoulder mass.
Model fig13_heavy(Eigen::Vector2d g, const std::vector<std::string>& sets) {
  nlohmann::json j = test::read_case(test::repo_path("cases/fig13_config2_forward_endmass.json"));
  j["gravity"] = {g.x(), g.y()};
  j["arm"]["shoulder_inertia"] = 1.7;
  j["arm"]["shoulder_mass"] = 3.0;
  std::vector<std::string> s = {"formulation=consistent", "beam.discretisation=spectral"};
  s.insert(s.end(), sets.begin(), sets.end());
  return test::model_of(j, s);
}
// Gravity along the hub axis at t = 0: the straight beam starts in
// equilibrium. Across it, a run starts with the whole static deflection
// missing and the beam's reactions ring undamped by as much as the load
// itself, whatever EI (measured with (0.7, -9.81) at EI x 1e6: torque1 207 N m
// off the rigid arm, 0.54 of peak): physics rather than error.
const Eigen::Vector2d kAxialGravity(-9.81, 0.0);

double peak(const std::vector<double>& x) {
  double p = 0;
  for (double v : x) p = std::max(p, std::abs(v));
  return p;
}

}  // namespace

TEST_CASE("spectral joint forces, rigid limit: a = 0 against a rigid 2R+P arm, and a run with EI x 1e6") {
  // Gravity, shoulder inertia and mass, hub mass and inertia, end mass, all
  // three joints moving (fig13). Measured: 7.4e-16 of peak at most.
  const Model m = fig13_heavy({0.7, -9.81}, {"beam.EI=7.5665e8"});
  spectral::JointForceEvaluator ev(m, m.beam.modes);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(m.beam.modes);
  double err[4] = {}, pk[4] = {};
  for (double t = 0.0; t <= 4.0; t += 0.05) {
    const JointValue a = evaluate(m.theta1, t), b = evaluate(m.theta2, t), L = evaluate(m.slide, t);
    const spectral::ForceSample f = ev.at(a, b, L, z, z, z);
    const Rigid r = rigid_arm(m, a, b, L);
    const double d[4] = {f.joints.torque1 - r.torque1, f.joints.torque2 - r.torque2, f.joints.slide_force - r.slide,
                         f.energy - r.energy};
    const double v[4] = {r.torque1, r.torque2, r.slide, r.energy};
    for (int j = 0; j < 4; ++j) err[j] = std::max(err[j], std::abs(d[j])), pk[j] = std::max(pk[j], std::abs(v[j]));
  }
  for (int j = 0; j < 4; ++j) {
    INFO("column " << j << " (torque1, torque2, slide_force, energy): max " << err[j] << " of peak " << pk[j]);
    CHECK(err[j] < 1e-12 * pk[j]);
  }
  // Second order in a, whatever a: f(s) = f(s a, s a', s a'') is a
  // quadratic in s, so its third difference vanishes (measured 4e-16 of the
  // value); a truncation that kept order 3 or 4 would leave 6 c3 + 36 c4.
  const JointValue a = evaluate(m.theta1, 2.1), b = evaluate(m.theta2, 2.1), L = evaluate(m.slide, 2.1);
  Eigen::VectorXd q(m.beam.modes), qd(m.beam.modes), qdd(m.beam.modes);
  for (int k = 0; k < m.beam.modes; ++k) q[k] = 0.02 / (k + 1), qd[k] = 0.1 * std::cos(k), qdd[k] = std::sin(3.0 * k);
  double f[4][4];
  for (int i = 0; i < 4; ++i) {
    const spectral::ForceSample s = ev.at(a, b, L, i * q, i * qd, i * qdd);
    f[i][0] = s.joints.torque1, f[i][1] = s.joints.torque2, f[i][2] = s.joints.slide_force, f[i][3] = s.energy;
  }
  for (int j = 0; j < 4; ++j) {
    const double third = f[3][j] - 3 * f[2][j] + 3 * f[1][j] - f[0][j], second = f[2][j] - 2 * f[1][j] + f[0][j];
    INFO("column " << j << ": third difference " << third << ", second " << second);
    CHECK(std::abs(second) > 1e-5 * std::abs(f[0][j]));  // the second-order terms are there
    CHECK(std::abs(third) < 1e-11 * (std::abs(f[0][j]) + std::abs(second)));
  }
  // The evaluation at a sample allocates nothing (its scratch is the evaluator's).
  const long before = test::allocation_count();
  const spectral::ForceSample f1 = ev.at(1.3, q, qd, qdd);
  CHECK(test::allocation_count() == before);
  CHECK(std::isfinite(f1.joints.torque1));

  // A whole run on the stiff beam: what is left is the elastic ripple.
  // Measured RMS (max) of peak: torque1 1.9e-7 (6.1e-6), torque2 5.1e-7
  // (1.6e-5), slide_force 3.2e-8 (8.8e-8).
  const Model mr = fig13_heavy(kAxialGravity, {"beam.EI=7.5665e8"});
  const Columns c = run_columns(mr, mr.output_interval);
  REQUIRE(c.result.ok);
  std::vector<double> ref[3];
  for (double t : c.t) {
    const Rigid r = rigid_arm(mr, evaluate(mr.theta1, t), evaluate(mr.theta2, t), evaluate(mr.slide, t));
    ref[0].push_back(r.torque1), ref[1].push_back(r.torque2), ref[2].push_back(r.slide);
  }
  for (int j = 0; j < 3; ++j) {
    const ErrorMetrics e = error_metrics(c.col(j), ref[j]);
    INFO("run, column " << j << ": RMS " << e.rms / e.peak_ref << ", max " << e.max_abs / e.peak_ref << " of peak");
    CHECK(e.rms < 1.5e-6 * e.peak_ref);
    CHECK(e.max_abs < 4e-5 * e.peak_ref);
  }
}

TEST_CASE("spectral joint forces: power balance, energy(t) - energy(0) against joint_work, falling with the sample interval") {
  // The spectral equations are the a rows of the same second-order
  // Lagrangian, so energy - work is the trapezoidal rule's error alone:
  // O(dt^2), and Richardson's extrapolation of the work O(dt^4) or better.
  // Measured (fig13, end mass, gravity, shoulder; peak energy 331 J):
  //   max |E - E0 - W| 5.2e-3 / 1.3e-3 / 3.3e-4 J at dt = 10 / 5 / 2.5 ms,
  //   Richardson 1.3e-5 / 1.7e-6 J at 5 / 2.5 ms.
  std::vector<double> coarse;
  double prev = 0.0, E_peak = 0.0;
  for (double dt : {0.01, 0.005, 0.0025}) {
    const Model m = fig13_heavy(kAxialGravity, {"solver.rtol=1e-10", "solver.atol=1e-14"});
    const Columns c = run_columns(m, dt);
    REQUIRE(c.result.ok);
    E_peak = peak(c.energy);
    double d = 0.0, rich = 0.0;
    for (size_t i = 0; i < c.t.size(); ++i) d = std::max(d, std::abs(c.energy[i] - c.energy[0] - c.work[i]));
    for (size_t i = 0; i < coarse.size(); ++i)  // the coarse run's samples are every other one here
      rich = std::max(rich, std::abs(c.energy[2 * i] - c.energy[0] - (4.0 * c.work[2 * i] - coarse[i]) / 3.0));
    INFO("dt " << dt << ": max |E - E0 - W| " << d << " J, Richardson " << rich << " J, peak energy " << E_peak);
    CHECK(d < 2e-5 * E_peak * (dt / 0.01) * (dt / 0.01));
    if (prev > 0.0) {
      CHECK(d < 0.3 * prev);
      CHECK(rich < 6e-8 * E_peak * (dt / 0.005) * (dt / 0.005));
    }
    prev = d, coarse = c.work;
  }
}

TEST_CASE("spectral joint forces agree with the FE model: fig13 with end mass and fig10, consistent, n = 32, EI x 1, 8, 100") {
  // RMS of the FE's torque1, torque2, slide_force minus the spectral
  // reference's, of the reference's peak. Measured (radau9 at rtol 1e-9; the
  // reference 24 modes, rtol 1e-10, itself within 7e-7 of 32 modes at 1e-12):
  //   fig13 end mass  EI x1    2.5e-3  8.3e-4  7.0e-4   (n = 64: 4.3e-4 1.2e-4 1.0e-4)
  //                   EI x8    2.5e-5  8.9e-6  1.3e-5
  //                   EI x100  2.2e-5  1.9e-5  4.0e-6
  //   fig10           EI x1    9.3e-4  5.5e-4  7.8e-5
  //                   EI x8    2.4e-5  1.6e-5  7.8e-6
  //                   EI x100  5.9e-5  4.7e-5  4.5e-6
  // Before the first node release (t < 0.95 s) fig13 x1 agrees to 6e-6 (max):
  // the rest is the FE's node-release transients (a node released at rest
  // rings at EI / eps^3), and falls with n. Bounds 1.5x the measured.
  struct Case {
    const char* name;
    double scale;
    double rms[3];
  };
  const Case cases[] = {{"fig13_config2_forward_endmass", 1.0, {2.5e-3, 8.3e-4, 7.0e-4}},
                        {"fig13_config2_forward_endmass", 8.0, {2.5e-5, 8.9e-6, 1.3e-5}},
                        {"fig13_config2_forward_endmass", 100.0, {2.2e-5, 1.9e-5, 4.0e-6}},
                        {"fig10_config1_forward", 1.0, {9.3e-4, 5.5e-4, 7.8e-5}},
                        {"fig10_config1_forward", 8.0, {2.4e-5, 1.6e-5, 7.8e-6}},
                        {"fig10_config1_forward", 100.0, {5.9e-5, 4.7e-5, 4.5e-6}}};
  for (const Case& k : cases) {
    const std::string path = test::repo_path(std::string("cases/") + k.name + ".json");
    const std::string EI = "beam.EI=" + std::to_string(756.65 * k.scale);
    const Model ms = load_case(path, {"formulation=consistent", "beam.discretisation=spectral", EI, "solver.rtol=1e-10",
                                      "solver.atol=1e-14"});
    const Model mf = load_case(path, {"formulation=consistent", "beam.elements=32", "solver.rtol=1e-9", EI});
    const Columns s = run_columns(ms, ms.output_interval), f = run_columns(mf, mf.output_interval);
    REQUIRE(s.result.ok);
    REQUIRE(f.result.ok);
    REQUIRE(s.t.size() == f.t.size());
    for (int j = 0; j < 3; ++j) {
      const ErrorMetrics e = error_metrics(f.col(j), s.col(j));
      INFO(k.name << " EI x" << k.scale << " column " << j << ": RMS " << e.rms / e.peak_ref << ", max "
                  << e.max_abs / e.peak_ref << " of peak " << e.peak_ref);
      CHECK(e.rms < 1.5 * k.rms[j] * e.peak_ref);
    }
  }
}
