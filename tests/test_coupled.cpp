// Force-driven joints (the coupled solve of core/integrator.cpp, docs/
// coupled-dynamics.md section 6) against answers that share none of its code:
//  - free motion: the angular momentum about the ground joint, computed here
//    from the bodies' positions and velocities by composite Simpson
//    quadrature along the beam (shape_at, not the solver's rows), stays
//    constant with no joint torque and no gravity; so does the energy;
//  - inverse then forward: the torque a prescribed motion needs (the
//    inverse dynamics) played back as a table reproduces the motion and the
//    tip deflection, closer as the table gets finer.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/shape.hpp"
#include "tests/support.hpp"

using namespace slidelink;
using nlohmann::json;

namespace {

// The paper's beam at a held free length on a massive arm, both rotary
// joints free and torque-free, spinning, the beam released bent.
json free_floating_case() {
  return json::parse(R"({
    "name": "ff", "beam": {"length": 3.6, "mass_per_length": 4.015, "EI": 756.65, "elements": 4, "end_mass": 2.0},
    "hub": {"length": 0.2, "mass": 5.0, "inertia": 0.5},
    "arm": {"shoulder_length": 1.0, "shoulder_mass": 3.0, "shoulder_inertia": 1.0},
    "joints": {"theta1": {"profile": "torque", "start": 0.0, "rate": 0.5, "constant": 0.0},
               "theta2": {"profile": "torque", "start": 0.2, "rate": -0.3, "constant": 0.0},
               "slide": {"profile": "hold", "start": 2.4}},
    "initial": {"tip_deflection": 0.02}, "formulation": "consistent", "duration": 2.0,
    "output": {"interval": 0.02}, "solver": {"method": "dopri5"}})");
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Angular momentum about the ground joint [kg m^2/s] of the sample: shoulder,
// hub, end mass and the beam, r = o + (x1 - delta) e1 + u e2 at each
// material point with delta = 1/2 int_exit u'^2 (the axial shortening).
double angular_momentum(const Model& m, const Sample& smp) {
  const Kinematics& k = *smp.kin;
  const Eigen::VectorXd &q = *smp.q, &qd = *smp.qd;
  const double L = k.L.q, w = k.theta_dot, rho = m.beam.mass_per_length;
  double H = m.arm.shoulder_inertia * k.theta1.qd + m.hub.mass * cross(k.o, k.o_dot) + m.hub.inertia * w;
  auto point = [&](double s, double delta, double delta_dot, double u, double ud, double mass) {
    const double x1 = k.S + s;
    const Eigen::Vector2d r = k.o + (x1 - delta) * k.e1 + u * k.e2;
    // Material points slide with the beam: x1' = S' = L'.
    const Eigen::Vector2d v = k.o_dot + (k.L.qd - delta_dot) * k.e1 + ((x1 - delta) * w + ud) * k.e2 - u * w * k.e1;
    return mass * cross(r, v);
  };
  // Panels end on the exit and on every node so the integrand is smooth
  // inside each (Simpson, 64 panels per element).
  std::vector<double> bounds = {0.0, m.beam.length - L};
  for (int i = 1; i < m.beam.elements; ++i)
    if (i * m.element_length > bounds[1]) bounds.push_back(i * m.element_length);
  bounds.push_back(m.beam.length);
  double delta = 0.0, delta_dot = 0.0;  // running shortening and its rate at the panel start
  double beam = 0.0;
  for (size_t b = 0; b + 1 < bounds.size(); ++b) {
    const int panels = 64;
    const double a = bounds[b], h = (bounds[b + 1] - a) / panels;
    for (int p = 0; p < panels; ++p) {
      const double s0 = a + p * h;
      double f[3], d[3], u[3], ud[3];  // 1/2 u'^2, its rate its rate, u and its rate at the panel's start, middle, end
      for (int c = 0; c < 3; ++c) {
        const double s = s0 + 0.5 * c * h;
        const ShapePoint sp = shape_at(m, q, s, L), sv = shape_at(m, qd, s, L);
        // A material point's deflection on the free segment depends on L as
        // well (its shape functions span the free length): u' = N q' + du/dL L'.
        const double eps = 1e-6;
        const ShapePoint up = shape_at(m, q, s, L + eps), um = shape_at(m, q, s, L - eps);
        const double w_L = (up.w - um.w) / (2 * eps), slope_L = (up.slope - um.slope) / (2 * eps);
        const double w_rate = sv.w + w_L * k.L.qd, slope_rate = sv.slope + slope_L * k.L.qd;
        f[c] = 0.5 * sp.slope * sp.slope, d[c] = sp.slope * slope_rate, u[c] = sp.w, ud[c] = w_rate;
      }
      // delta at the midpoint (trapezoid over the half panel, O(h^2) on a second-order quantity) and the end.
      const double dm = delta + 0.25 * h * (f[0] + f[1]), dmd = delta_dot + 0.25 * h * (d[0] + d[1]);
      const double de = delta + h / 6 * (f[0] + 4 * f[1] + f[2]), ded = delta_dot + h / 6 * (d[0] + 4 * d[1] + d[2]);
      const double ds[3] = {delta, dm, de}, dds[3] = {delta_dot, dmd, ded};
      double g[3];
      for (int c = 0; c < 3; ++c) {
        const double s = s0 + 0.5 * c * h;
        g[c] = point(s, ds[c], dds[c], u[c], ud[c], rho);
      }
      beam += h / 6 * (g[0] + 4 * g[1] + g[2]);
      delta = de, delta_dot = ded;
    }
  }
  H += beam + point(m.beam.length, delta, delta_dot, q[m.dofs - 2], qd[m.dofs - 2], m.beam.end_mass);
  return H;
}

struct Drift {
  double energy = 0, momentum = 0;  // largest |X(t) - X(0)| [J], [kg m^2/s]
  double E0 = 0, H0 = 0;
  double swing = 0;                 // largest |theta2(t) - theta2(0)|: the motion is not trivial [rad]
  double L_min = INFINITY, L_max = 0;  // the free length's range [m]
  int segments = 0;
};
// Free motion of `base` (free_floating_case() unless given) at rtol, released with tip deflection w0.
Drift free_drift(double rtol, double w0 = 0.02, const std::string& method = "dopri5", json base = free_floating_case()) {
  const Model m = test::model_of(base, {setting("solver.rtol", rtol), setting("solver.atol", rtol * 1e-3),
                                        setting("initial.tip_deflection", w0), "solver.method=" + method});
  Drift d;
  bool first = true;
  const RunResult r = simulate(m, m.output_interval, [&](const Sample& s) {
    const double H = angular_momentum(m, s);
    if (first) d.E0 = s.energy, d.H0 = H, first = false;
    d.energy = std::max(d.energy, std::abs(s.energy - d.E0));
    d.momentum = std::max(d.momentum, std::abs(H - d.H0));
    d.swing = std::max(d.swing, std::abs(s.kin->theta2.q - 0.2));
    d.L_min = std::min(d.L_min, s.kin->L.q), d.L_max = std::max(d.L_max, s.kin->L.q);
    // A free joint reports the force applied to it: zero here.
    CHECK(std::abs(s.joints.torque1) < 1e-8 * std::abs(d.E0));
    CHECK(std::abs(s.joints.torque2) < 1e-8 * std::abs(d.E0));
    if (m.drives[2].free) CHECK(std::abs(s.joints.slide_force) < 1e-12);
  });
  REQUIRE(r.ok);
  d.segments = r.stats.segments;
  return d;
}

}  // namespace

TEST_CASE("free motion, consistent, no gravity or joint torque: energy and angular momentum about the ground joint stay constant (energy closer with the tolerance, momentum to the model's third-order truncation)") {
  const Drift a = free_drift(1e-6), b = free_drift(1e-9), c = free_drift(1e-9, 0.01), d = free_drift(1e-9, 0.005);
  INFO("energy " << a.E0 << " J: drift " << a.energy << " (rtol 1e-6), " << b.energy << " (1e-9); momentum "
                 << a.H0 << ": drift " << a.momentum << ", " << b.momentum << " at w0 = 0.02 m, " << c.momentum
                 << " at 0.01, " << d.momentum << " at 0.005; theta2 swing " << a.swing);
  CHECK(a.swing > 0.2);  // the joints do move against each other
  // Measured: 5.4e-9 and 7.2e-12 of E.
  CHECK(b.energy < 1e-10 * a.E0);
  CHECK(b.energy < a.energy / 100);
  // The equations are the Lagrangian truncated at second order in the
  // deflection: they conserve its momentum exactly, and the true angular
  // momentum computed here to within third-order terms. Measured: 2.2e-6,
  // 2.9e-7, 4.0e-8 of H at 0.02, 0.01, 0.005 m (ratios 7.6 and 7.1); a
  // second-order mistake would fall as 4.
  CHECK(b.momentum / c.momentum > 6);
  CHECK(c.momentum / d.momentum > 6);
  CHECK(d.momentum < 1e-7 * std::abs(a.H0));
  MESSAGE("free motion: energy drift " << a.energy / a.E0 << " / " << b.energy / a.E0
                                        << " of E (rtol 1e-6 / 1e-9); momentum drift " << b.momentum / std::abs(a.H0)
                                        << " / " << c.momentum / std::abs(a.H0) << " / " << d.momentum / std::abs(a.H0)
                                        << " of H (w0 = 0.02 / 0.01 / 0.005 m)");
}

namespace {

// The manoeuvre of the inverse-forward test: theta2 swings through a
// cycloid on a fixed shoulder (theta1 held), the beam at a held length with
// an end mass, consistent.
json swing_case() {
  json j = free_floating_case();
  j["joints"]["theta1"] = {{"profile", "hold"}, {"start", 0.0}};
  j["joints"]["theta2"] = {{"profile", "cycloidal"}, {"start", 0.0}, {"delta", 0.5}, {"time", 1.5}};
  j["initial"]["tip_deflection"] = 0.0;
  j["duration"] = 2.0;
  j["solver"] = {{"method", "dopri5"}, {"rtol", 1e-10}, {"atol", 1e-13}};
  return j;
}

struct Motion {
  std::vector<double> t, theta2, tip, torque1, torque2;
};
Motion record(const Model& m, double interval) {
  Motion r;
  REQUIRE(simulate(m, interval, [&](const Sample& s) {
            r.t.push_back(s.t);
            r.theta2.push_back(s.kin->theta2.q);
            r.tip.push_back(s.tip_deflection);
            r.torque1.push_back(s.joints.torque1);
            r.torque2.push_back(s.joints.torque2);
          }).ok);
  return r;
}

// Inverse dynamics at spacing dt, played back as theta2's torque table: the
// largest errors in theta2 [rad] and in the tip deflection [m], sampled
// every 0.01 s, and the peak tip deflection.
struct Replay {
  double theta2 = 0, tip = 0, peak = 0;
};
Replay replay(double dt) {
  const Model prescribed = test::model_of(swing_case());
  const Motion inv = record(prescribed, dt);
  json j = swing_case();
  json table = json::array();
  for (size_t i = 0; i < inv.t.size(); ++i) table.push_back({inv.t[i], inv.torque2[i]});
  j["joints"]["theta2"] = {{"profile", "torque"}, {"start", 0.0}, {"rate", 0.0}, {"table", table}};
  const Model driven = test::model_of(j);
  const Motion ref = record(prescribed, 0.01), fwd = record(driven, 0.01);
  REQUIRE(ref.t.size() == fwd.t.size());
  Replay e;
  for (size_t i = 0; i < ref.t.size(); ++i) {
    e.theta2 = std::max(e.theta2, std::abs(fwd.theta2[i] - ref.theta2[i]));
    e.tip = std::max(e.tip, std::abs(fwd.tip[i] - ref.tip[i]));
    e.peak = std::max(e.peak, std::abs(ref.tip[i]));
    // The free joint reports the torque the table applies, the held one what it needs.
    if (std::abs(fwd.t[i] - std::round(fwd.t[i] / dt) * dt) < 1e-12)
      CHECK(fwd.torque2[i] == doctest::Approx(inv.torque2[static_cast<size_t>(std::round(fwd.t[i] / dt))]).epsilon(1e-9));
  }
  return e;
}

}  // namespace

TEST_CASE("inverse then forward: the recorded torque played back as a table gives the motion and the tip deflection back, closer with a finer table") {
  const Replay a = replay(0.02), b = replay(0.005);
  INFO("theta2 error " << a.theta2 << " / " << b.theta2 << " rad, tip error " << a.tip << " / " << b.tip
                       << " m of peak " << a.peak << " (table spacing 0.02 / 0.005 s)");
  // Linear interpolation of a smooth torque: the error falls as the spacing squared (16x here).
  CHECK(b.theta2 < a.theta2 / 8);
  CHECK(b.tip < a.tip / 8);
  CHECK(b.theta2 < 1e-4);
  CHECK(b.tip < 1e-3 * a.peak);
  MESSAGE("inverse-forward: theta2 error " << a.theta2 << " / " << b.theta2 << " rad, tip " << a.tip / a.peak
                                           << " / " << b.tip / a.peak << " of peak (tables at 0.02 / 0.005 s)");
}

TEST_CASE("a PD-driven joint reports the torque its law applies and tracks its reference") {
  json j = swing_case();
  j["joints"]["theta2"] = {{"profile", "torque"}, {"start", 0.0},
                           {"pd", {{"kp", 2e4}, {"kd", 2e3},
                                   {"reference", {{"profile", "cycloidal"}, {"start", 0.0}, {"delta", 0.5}, {"time", 1.5}}}}}};
  j["solver"] = {{"method", "dopri5"}};
  const Model m = test::model_of(j);
  double worst = 0;
  REQUIRE(simulate(m, 0.01, [&](const Sample& s) {
            const JointValue r = evaluate(m.drives[1].force.reference, s.t);
            const double tau = 2e4 * (r.q - s.kin->theta2.q) + 2e3 * (r.qd - s.kin->theta2.qd);
            CHECK(s.joints.torque2 == doctest::Approx(tau).epsilon(1e-9).scale(1.0));
            worst = std::max(worst, std::abs(r.q - s.kin->theta2.q));
          }).ok);
  INFO("largest tracking error " << worst << " rad");
  CHECK(worst < 0.05);
  CHECK(worst > 0.0);
}

TEST_CASE("force-driven joints: bad definitions fail at load with the key's path") {
  auto error_of = [](auto edit) {
    json j = free_floating_case();
    edit(j);
    try {
      test::model_of(j);
    } catch (const LoadError& e) {
      return std::string(e.path());
    }
    return std::string("(loaded)");
  };
  CHECK(error_of([](json& j) { j["joints"]["theta1"]["profile"] = "force"; }) == "joints.theta1.profile");
  CHECK(error_of([](json& j) { j["joints"]["theta1"].erase("constant"); }) == "joints.theta1.constant");
  CHECK(error_of([](json& j) { j["joints"]["theta1"]["table"] = json::array({{0, 1}}); }) == "joints.theta1.pd");
  CHECK(error_of([](json& j) {
          j["joints"]["theta2"].erase("constant");
          j["joints"]["theta2"]["table"] = json::array({{0, 1}, {0, 2}});
        }) == "joints.theta2.table[1]");
  CHECK(error_of([](json& j) {
          j["joints"]["theta2"].erase("constant");
          j["joints"]["theta2"]["table"] = json::array({{0, 1}, {1}});
        }) == "joints.theta2.table[1]");
  CHECK(error_of([](json& j) {
          j["joints"]["theta2"].erase("constant");
          j["joints"]["theta2"]["pd"] = {{"kp", -1.0}, {"reference", {{"profile", "hold"}, {"start", 0.0}}}};
        }) == "joints.theta2.pd.kp");
  CHECK(error_of([](json& j) {
          j["joints"]["theta2"].erase("constant");
          j["joints"]["theta2"]["pd"] = {{"kp", 1.0}, {"reference", {{"profile", "torque"}, {"start", 0.0}}}};
        }) == "joints.theta2.pd.reference.profile");
  CHECK(error_of([](json& j) { j["joints"]["theta1"]["constant"] = "x"; }) == "joints.theta1.constant");
  CHECK(error_of([](json& j) { j["joints"]["theta1"]["speed"] = 1.0; }) == "joints.theta1.speed");
  CHECK(error_of([](json& j) { j["solver"]["method"] = "cvode_bdf"; }) == "solver.method");
  CHECK(error_of([](json& j) { j["joints"]["slide"] = {{"profile", "torque"}, {"start", 2.0}, {"constant", 0.0}}; }) ==
        "joints.slide.profile");
  // Without solver.method a force-driven case gets radau9, as any other.
  json j = free_floating_case();
  j.erase("solver");
  CHECK(test::model_of(j).solver.method == Method::radau9);
}

TEST_CASE("every case in cases/coupled loads and runs its first 0.3 s cleanly, its free joints reporting their laws") {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::repo_path("cases/coupled"))) {
    if (e.path().extension() != ".json") continue;
    INFO(e.path().string());
    const Model m = load_case(e.path().string(), {"duration=0.3"});
    CHECK(m.free_joints > 0);
    REQUIRE(simulate(m, 0.05, [&](const Sample& s) {
              const double applied[3] = {s.joints.torque1, s.joints.torque2, s.joints.slide_force};
              for (int j = 0; j < 3; ++j) {
                if (!m.drives[j].free) continue;
                const double q = j == 0 ? s.kin->theta1.q : s.kin->theta2.q, qd = j == 0 ? s.kin->theta1.qd : s.kin->theta2.qd;
                CHECK(applied[j] == doctest::Approx(m.drives[j].force.at(s.t, q, qd)).epsilon(1e-9).scale(1.0));
              }
            }).ok);
    ++n;
  }
  CHECK(n == 4);
}

namespace {

// theta2 PD-driven through the swing's cycloid, end mass: the integrators'
// common test case, and its reference by dopri5 at rtol 1e-10 (explicit: no
// Newton, no iteration matrix; computed once).
json pd_swing_case() {
  json j = swing_case();
  j["joints"]["theta2"] = {{"profile", "torque"}, {"start", 0.0},
                           {"pd", {{"kp", 2e4}, {"kd", 2e3},
                                   {"reference", {{"profile", "cycloidal"}, {"start", 0.0}, {"delta", 0.5}, {"time", 1.5}}}}}};
  return j;
}
const Motion& pd_swing_reference() {
  static const Motion ref = record(test::model_of(pd_swing_case()), 0.01);
  return ref;
}
// The largest tip error against the reference, of its peak, of a run with `overrides`.
double pd_swing_error(const std::vector<std::string>& overrides, RunStats* stats) {
  const Motion& ref = pd_swing_reference();
  const Model m = test::model_of(pd_swing_case(), overrides);
  Motion r;
  const RunResult res = simulate(m, 0.01, [&](const Sample& s) { r.tip.push_back(s.tip_deflection); });
  INFO(res.failure);
  REQUIRE(res.ok);
  *stats = res.stats;
  REQUIRE(r.tip.size() == ref.tip.size());
  double e = 0, peak = 0;
  for (size_t i = 0; i < r.tip.size(); ++i) e = std::max(e, std::abs(r.tip[i] - ref.tip[i])), peak = std::max(peak, std::abs(ref.tip[i]));
  return e / peak;
}

}  // namespace

TEST_CASE("generalized-alpha on the coupled equations: second order against dopri5 at a tight tolerance (PD-driven theta2, end mass)") {
  auto error_at = [&](double dt, RunStats* stats) {
    return pd_swing_error({"solver.method=generalized_alpha", setting("solver.dt", dt), "solver.rho_inf=1"}, stats);
  };
  RunStats sa, sb;
  const double a = error_at(2e-3, &sa), b = error_at(1e-3, &sb);
  const double sweeps = double(sb.newton_iters) / sb.steps;
  INFO("tip error / peak " << a << " (dt 2 ms), " << b << " (1 ms); Newton sweeps per step " << sweeps);
  CHECK(a / b > 3.0);  // second order: 4
  CHECK(b < 2e-3);
  CHECK(sweeps < 6);
  MESSAGE("generalized-alpha coupled: tip error " << a << " / " << b << " of peak at dt 2 / 1 ms, " << sweeps
                                                  << " sweeps per step");
}

TEST_CASE("radau9 and radau5 on the coupled equations (Newton on the stage equations, bordered blocks): against dopri5 at a tight tolerance, closer with the tolerance") {
  for (const std::string method : {"radau9", "radau5"}) {
    auto error_at = [&](double rtol, RunStats* stats) {
      return pd_swing_error({"solver.method=" + method, setting("solver.rtol", rtol),
                             setting("solver.atol", rtol * 1e-2)}, stats);
    };
    RunStats sa, sb;
    const double a = error_at(1e-5, &sa), b = error_at(1e-8, &sb);
    const double sweeps = double(sb.newton_iters) / sb.steps, rejected = double(sb.rejected) / sb.steps;
    INFO(method << ": tip error / peak " << a << " (rtol 1e-5), " << b << " (1e-8); sweeps per step " << sweeps
                << ", rejected per step " << rejected);
    // Measured: radau9 3.6e-7 / 4.4e-10, radau5 2.0e-6 / 2.6e-9; 1.9-2.2 sweeps per step.
    CHECK(b < a / 100);
    CHECK(b < 1e-8);
    CHECK(sweeps < 4);
    CHECK(rejected < 0.2);
    MESSAGE(method << " coupled: tip error " << a << " / " << b << " of peak at rtol 1e-5 / 1e-8, " << sweeps
                   << " sweeps and " << rejected << " rejections per step");
  }
  // Free motion: the energy drift falls with the tolerance. Measured: 6.2e-10
  // and 7.8e-12 of E at rtol 1e-6 and 1e-9.
  const Drift a = free_drift(1e-6, 0.02, "radau9"), b = free_drift(1e-9, 0.02, "radau9");
  INFO("radau9 free motion: energy drift " << a.energy / a.E0 << " / " << b.energy / a.E0 << " of E");
  CHECK(b.energy < a.energy / 30);
  CHECK(b.energy < 1e-10 * a.E0);
  MESSAGE("radau9 free motion: energy drift " << a.energy / a.E0 << " / " << b.energy / a.E0 << " of E (rtol 1e-6 / 1e-9)");
}

namespace {

// theta2 swings through the swing's cycloid while the slide deploys 1.8 ->
// 2.8 m through a cycloid of its own: node 1 is released on the way.
json deploy_swing_case() {
  json j = swing_case();
  j["joints"]["slide"] = {{"profile", "cycloidal"}, {"start", 1.8}, {"delta", 1.0}, {"time", 1.5}};
  j["solver"] = {{"method", "radau9"}, {"rtol", 1e-10}, {"atol", 1e-13}};
  return j;
}

struct SlideReplay {
  double theta2 = 0, L = 0, tip = 0, peak = 0;  // largest errors [rad, m, m], peak tip deflection [m]
  double event = 0;                             // largest difference of the located mesh events from the prescribed run's [s]
  int segments = 0, expected_segments = 0;      // the forward run's, and table rows + the prescribed run's mesh events + 1
};
// The torque on theta2 and the force on the slide a prescribed run needs,
// recorded every dt and played back as tables on both joints, now free:
// the slide's mesh events are found during the forward run. Its events
// are compared with the prescribed run's, which mesh_event_times finds
// from the profile before the run (bisection on L(t), no dense output).
SlideReplay replay_slide(double dt) {
  const Model prescribed = test::model_of(deploy_swing_case());
  REQUIRE(prescribed.mesh_events.size() == 4);
  json torque = json::array(), force = json::array();
  REQUIRE(simulate(prescribed, dt, [&](const Sample& s) {
            torque.push_back({s.t, s.joints.torque2});
            force.push_back({s.t, s.joints.slide_force});
          }).ok);
  json j = deploy_swing_case();
  j["joints"]["theta2"] = {{"profile", "torque"}, {"start", 0.0}, {"rate", 0.0}, {"table", torque}};
  j["joints"]["slide"] = {{"profile", "force"}, {"start", 1.8}, {"rate", 0.0}, {"table", force}};
  const Model driven = test::model_of(j);
  CHECK(driven.mesh_events.empty());
  struct Rec {
    std::vector<double> theta2, L, tip;
  } ref, fwd;
  auto rec = [](Rec& r) {
    return [&r](const Sample& s) {
      r.theta2.push_back(s.kin->theta2.q);
      r.L.push_back(s.kin->L.q);
      r.tip.push_back(s.tip_deflection);
    };
  };
  REQUIRE(simulate(prescribed, 0.01, rec(ref)).ok);
  const RunResult res = simulate(driven, 0.01, rec(fwd));
  INFO(res.failure);
  REQUIRE(res.ok);
  REQUIRE(fwd.tip.size() == ref.tip.size());
  SlideReplay e;
  for (size_t i = 0; i < ref.tip.size(); ++i) {
    e.theta2 = std::max(e.theta2, std::abs(fwd.theta2[i] - ref.theta2[i]));
    e.L = std::max(e.L, std::abs(fwd.L[i] - ref.L[i]));
    e.tip = std::max(e.tip, std::abs(fwd.tip[i] - ref.tip[i]));
    e.peak = std::max(e.peak, std::abs(ref.tip[i]));
  }
  REQUIRE(res.slide_events.size() == prescribed.mesh_events.size());
  for (size_t i = 0; i < res.slide_events.size(); ++i)
    e.event = std::max(e.event, std::abs(res.slide_events[i] - prescribed.mesh_events[i]));
  e.segments = res.stats.segments;
  e.expected_segments = static_cast<int>(driven.segment_ends.size() + prescribed.mesh_events.size()) + 1;
  return e;
}

}  // namespace

TEST_CASE("a force-driven slide: the recorded torque and slide force played back give the motion back, its mesh events found during the run where the prescribed run has them") {
  const SlideReplay a = replay_slide(0.02), b = replay_slide(0.005);
  INFO("theta2 error " << a.theta2 << " / " << b.theta2 << " rad, L error " << a.L << " / " << b.L << " m, tip error "
                       << a.tip / a.peak << " / " << b.tip / a.peak << " of peak, events " << a.event << " / " << b.event
                       << " s off (tables at 0.02 / 0.005 s); segments " << b.segments << " (expected "
                       << b.expected_segments << ")");
  CHECK(b.segments == b.expected_segments);  // as many events as the prescribed run's, none twice
  // The slide's own motion: the table's linear interpolation, second order (16x here).
  CHECK(b.L < a.L / 8);
  CHECK(b.L < 2e-4);
  // Each event where the prescribed run has it, to the timing the slide's error allows.
  CHECK(b.event < a.event / 8);
  CHECK(b.event < 1e-4);
  // The beam: a node is released at rest into a free segment of a fraction
  // of a millimetre, whose stiff mode (EI/eps^3) then rings in the forces a
  // prescribed motion needs; no table at these spacings carries that, and
  // it is sensitive to when the release happens, so the tip and theta2
  // errors stop shrinking past it. Bounded here; without node crossings the
  // same replay converges at second order (the test above).
  CHECK(b.tip < 5e-3 * b.peak);
  CHECK(b.theta2 < 1e-3);
  MESSAGE("inverse-forward with a free slide: L error " << a.L << " / " << b.L << " m, events " << a.event << " / "
                                                        << b.event << " s off, theta2 " << a.theta2 << " / " << b.theta2
                                                        << " rad, tip " << a.tip / a.peak << " / " << b.tip / a.peak
                                                        << " of peak (tables at 0.02 / 0.005 s)");
}

TEST_CASE("free motion with every joint free, the slide too: energy and angular momentum stay constant while no node crosses") {
  json j = free_floating_case();
  j["joints"]["slide"] = {{"profile", "force"}, {"start", 2.4}, {"rate", -0.05}, {"constant", 0.0}};
  j["duration"] = 1.0;
  auto drift = [&](double rtol, double w0 = 0.02) {
    const Drift d = free_drift(rtol, w0, "radau9", j);
    CHECK(d.segments == 1);
    CHECK(d.L_max - d.L_min > 0.02);  // the slide does move
    return d;
  };
  const Drift a = drift(1e-6), b = drift(1e-9), c = drift(1e-9, 0.01), d = drift(1e-9, 0.005), z = drift(1e-9, 0.0);
  INFO("energy " << a.E0 << " J: drift " << a.energy << " / " << b.energy << " (rtol 1e-6 / 1e-9); momentum " << a.H0
                 << ": drift " << b.momentum << " / " << c.momentum << " / " << d.momentum << " / " << z.momentum
                 << " at w0 = 0.02 / 0.01 / 0.005 / 0 m");
  CHECK(b.energy < a.energy / 30);
  CHECK(b.energy < 1e-10 * a.E0);
  // Third order in the deflection, as with the slide held (measured 2.1e-6,
  // 2.6e-7, 3.3e-8 of H: ratios 7.9). The momentum here takes the free
  // segment's shape functions moving with L into the material velocity
  // (du/dL L'); without that term it falls only as w0 (first order).
  CHECK(b.momentum / c.momentum > 6);
  CHECK(c.momentum / d.momentum > 6);
  CHECK(d.momentum < 1e-7 * std::abs(a.H0));
  CHECK(z.momentum < 1e-10 * std::abs(a.H0));
  MESSAGE("free slide, free motion: energy drift " << a.energy / a.E0 << " / " << b.energy / a.E0
                                                   << " of E (rtol 1e-6 / 1e-9), momentum " << b.momentum / std::abs(a.H0)
                                                   << " / " << c.momentum / std::abs(a.H0) << " / "
                                                   << d.momentum / std::abs(a.H0) << " of H (w0 = 0.02 / 0.01 / 0.005 m)");
}

TEST_CASE("free motion, paper formulation, every joint free, the slide too: the energy of its own Lagrangian stays constant") {
  // The paper's convective velocity S' u' gives its elastic rows gyroscopic
  // and softening terms; the rigid rows here are the same Lagrangian's
  // (core/joint_forces.cpp, convective_integrals). With the consistent
  // rigid rows beside the paper's elastic ones the energy drifted by
  // orders of magnitude more than the tolerance.
  json j = free_floating_case();
  j["formulation"] = "paper";
  j["joints"]["slide"] = {{"profile", "force"}, {"start", 2.4}, {"rate", -0.3}, {"constant", 0.0}};
  j["duration"] = 1.0;
  const Drift a = free_drift(1e-6, 0.02, "radau9", j), b = free_drift(1e-9, 0.02, "radau9", j);
  INFO("paper energy " << a.E0 << " J: drift " << a.energy << " / " << b.energy << " (rtol 1e-6 / 1e-9)");
  CHECK(a.segments == 1);
  CHECK(a.L_max - a.L_min > 0.1);
  CHECK(b.energy < a.energy / 30);
  CHECK(b.energy < 1e-10 * a.E0);
  MESSAGE("paper, free slide, free motion: energy drift " << a.energy / a.E0 << " / " << b.energy / a.E0
                                                          << " of E (rtol 1e-6 / 1e-9)");
}

TEST_CASE("paper formulation, coupled, with an end mass: the run stops where its own mass matrix loses positive definiteness, with time and cause") {
  // The paper pulls the end mass back by 1/2 L w'_tip^2, so the joints'
  // rows carry m_e L w'_tip w''_tip; at second order nothing holds the
  // kinetic energy positive once (m_e L w'_tip)^2 outweighs the tip slope's
  // own small inertia (docs/coupled-dynamics.md section 8). The coupled
  // solve's LDL^T of the joints' effective mass is what detects it; the
  // integrator's failure alone would read as a step-size collapse.
  const std::string path = test::repo_path("cases/coupled/config2_pd_endmass.json");
  const std::vector<std::string> paper = {"formulation=paper", "beam.elements=16", "solver.method=radau9"};
  const RunResult r = simulate(load_case(path, paper), 0.01, nullptr);
  CHECK_FALSE(r.ok);
  CHECK(r.failure.find("lost positive definiteness") != std::string::npos);
  CHECK(r.failure.find("end-mass shortening") != std::string::npos);
  CHECK(r.t_end < 3.0);
  MESSAGE("paper, n = 16, end mass: " << r.failure);
  // Without the end mass the same run goes to the end.
  std::vector<std::string> no_mass = paper;
  no_mass.push_back("beam.end_mass=0");
  const RunResult free = simulate(load_case(path, no_mass), 0.01, nullptr);
  CHECK(free.ok);
  CHECK(free.t_end == doctest::Approx(6.0));
}

TEST_CASE("every joint prescribed: the coupled path (solver.coupled) gives the kinematically driven solver's tip deflection to 1e-9 of peak") {
  // Two algorithms on the same equations: the kinematic path solves the
  // linear stage equations directly; the coupled path iterates Newton on
  // the stage residuals (Dynamics::coupled_residual) with the bordered
  // iteration matrix and the coupled solve's accelerations, none of which
  // the kinematic path runs. Both formulations (the consistent one with its
  // free segment and quasi-static nodes), every method that takes free joints.
  const std::string path = test::repo_path("cases/fig13_config2_forward_endmass.json");
  for (const std::string formulation : {"paper", "consistent"})
    for (const std::string method : {"radau9", "radau5", "generalized_alpha", "dopri5"}) {
      CAPTURE(formulation);
      CAPTURE(method);
      std::vector<std::string> set = {"formulation=" + formulation, "solver.method=" + method, "duration=2",
                                      "solver.rtol=1e-9", "solver.atol=1e-12"};
      auto tip = [&](bool coupled) {
        std::vector<std::string> with = set;
        with.push_back(std::string("solver.coupled=") + (coupled ? "true" : "false"));
        const Model m = load_case(path, with);
        CHECK(m.coupled == coupled);
        std::vector<double> w;
        const RunResult r = simulate(m, 0.01, [&](const Sample& smp) { w.push_back(smp.tip_deflection); });
        REQUIRE(r.ok);
        return w;
      };
      const std::vector<double> kin = tip(false), cpl = tip(true);
      REQUIRE(kin.size() == cpl.size());
      double peak = 0.0, diff = 0.0;
      for (size_t i = 0; i < kin.size(); ++i)
        peak = std::max(peak, std::abs(kin[i])), diff = std::max(diff, std::abs(kin[i] - cpl[i]));
      MESSAGE(formulation << " " << method << ": coupled path against kinematic, " << diff / peak << " of peak");
      CHECK(peak > 0.01);
      CHECK(diff < 1e-9 * peak);
    }
}

TEST_CASE("solver.coupled: a boolean, refused where there is no coupled path") {
  const std::string path = test::repo_path("cases/fig13_config2_forward_endmass.json");
  CHECK_THROWS_WITH(load_case(path, {"solver.coupled=1"}), doctest::Contains("solver.coupled"));
  CHECK_THROWS_WITH(load_case(path, {"solver.coupled=true", "formulation=consistent", "beam.discretisation=spectral"}),
                    doctest::Contains("solver.coupled"));
}

TEST_CASE("a force-driven slide pulled out of the hub stops the run cleanly, with its time and cause") {
  json j = free_floating_case();
  j["joints"]["slide"] = {{"profile", "force"}, {"start", 3.0}, {"rate", 0.0}, {"constant", 200.0}};
  const RunResult r = simulate(test::model_of(j, {"solver.method=radau9"}), 0.01, nullptr);
  CHECK_FALSE(r.ok);
  CHECK(r.failure.find("slide left the beam's range") != std::string::npos);
  CHECK(r.t_end < j["duration"].get<double>());
}
