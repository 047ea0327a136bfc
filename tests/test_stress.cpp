// Numerical stability stress suite (cases/stress/): each case either finishes
// inside its stated error bound or stops with a diagnostic that tells
// physical instability from numerical failure. Timings live in bench/.
#include <doctest/doctest.h>

#include <cmath>
#include <map>

#include "core/assemble.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace {

std::string stress(const std::string& name) { return test::repo_path("cases/stress/" + name + ".json"); }

// Max |generalized-alpha - dopri5 reference| / peak, both runs checked finite.
double disagreement(const std::string& path, const std::vector<std::string>& sets = {}) {
  std::vector<std::string> ga = sets, dp = sets;
  ga.insert(ga.begin(), "solver.method=generalized_alpha");
  dp.insert(dp.end(), {"solver.method=dopri5", "solver.rtol=1e-8", "solver.atol=1e-11"});
  const test::Trace a = test::run_trace(load_case(path, ga)), b = test::run_trace(load_case(path, dp));
  REQUIRE(a.result.ok);
  REQUIRE(b.result.ok);
  for (double w : a.tip) REQUIRE(std::isfinite(w));
  for (double w : b.tip) REQUIRE(std::isfinite(w));
  return test::max_diff(a.tip, b.tip) / b.peak();
}

}  // namespace

TEST_CASE("stress: fast deployment (3 m/s) while spinning (2 rad/s) - integrators within 2e-3 of peak") {
  const double d = disagreement(stress("fast_deploy_spin"));
  INFO("disagreement " << d);
  CHECK(d < 2e-3);  // measured 7.2e-4
}

TEST_CASE("stress: deep retraction 3.2 -> 0.3 m - integrators within 3.5e-2 of peak at dt = 2.5e-5, twice as far apart without the quasi-static rule") {
  // At 0.3 m the single short element rings at ~540 rad/s and the free
  // segment's own mode above 0.05 l at ~2e4 rad/s: generalized-alpha damps
  // what dopri5 resolves. Measured: dt 1e-3: 58%, 1e-4: 5.6%, 2.5e-5: 3.3%
  // (7.0% without the rule; 100% before the gyroscopic fix of issue 12).
  const double d = disagreement(stress("deep_retraction"), {"solver.dt=2.5e-5"});
  INFO("disagreement " << d);
  CHECK(d < 3.5e-2);
  const double off = disagreement(stress("deep_retraction"), {"solver.dt=2.5e-5", "solver.quasi_static_length=0"});
  INFO("without the quasi-static rule " << off);
  CHECK(off > 1.5 * d);  // the rule is what makes them agree
}

TEST_CASE("stress: a node exactly at, 1e-9 m inside and 1e-9 m outside the exit at t = 0") {
  // Continuity is checked with dopri5 at tight tolerance: a fixed-step method
  // changes its step count in the first segment when the event moves by 3e-9 s.
  const std::vector<std::string> tight = {"solver.method=dopri5", "solver.rtol=1e-10", "solver.atol=1e-13"};
  const test::Trace exact = test::run_trace(load_case(stress("exit_node_exact"), tight));
  const test::Trace in = test::run_trace(load_case(stress("exit_node_inside"), tight));
  const test::Trace out = test::run_trace(load_case(stress("exit_node_outside"), tight));
  REQUIRE(exact.result.ok);
  REQUIRE(in.result.ok);
  REQUIRE(out.result.ok);
  // Continuous in the initial position: 1e-9 m moves the trace by O(1e-8)
  // relative (measured 1.4e-8 both ways).
  CHECK(test::max_diff(exact.tip, in.tip) / exact.peak() < 1e-7);
  CHECK(test::max_diff(exact.tip, out.tip) / exact.peak() < 1e-7);
  for (const std::string c : {"exit_node_exact", "exit_node_inside", "exit_node_outside"}) {
    const double d = disagreement(stress(c), {"solver.dt=1e-4"});
    INFO(c << " disagreement " << d);
    CHECK(d < 1e-3);  // measured 2.1e-4 for each
  }
}

TEST_CASE("stress: violent axial acceleration with an end mass, below and beyond buckling") {
  const Model near = load_case(stress("violent_accel_near_buckling"));
  const test::Trace a = test::run_trace(near);
  REQUIRE(a.result.ok);
  INFO("near: buckling ratio " << a.result.buckling_ratio);
  CHECK(a.result.buckling_ratio > 0.5);
  CHECK(a.result.buckling_ratio < 1.0);
  CHECK(disagreement(stress("violent_accel_near_buckling")) < 5e-5);  // measured 1.1e-5
  // A moment beyond the Euler load: linear theory still integrates it, the run reports the ratio.
  const test::Trace b = test::run_trace(load_case(stress("violent_accel_beyond_buckling")));
  REQUIRE(b.result.ok);
  INFO("beyond: buckling ratio " << b.result.buckling_ratio);
  CHECK(b.result.buckling_ratio > 2.0);  // measured 4.6
  CHECK(b.result.buckling_ratio < 10.0);
  CHECK(disagreement(stress("violent_accel_beyond_buckling")) < 1.5e-4);  // measured 3.1e-5
}

TEST_CASE("stress: sustained compression beyond buckling stops with a physical-instability diagnostic") {
  for (std::string method : {"generalized_alpha", "dopri5"}) {
    const test::Trace t = test::run_trace(load_case(stress("column_beyond_buckling"), {"solver.method=" + method}));
    INFO(method << ": " << t.result.failure);
    CHECK_FALSE(t.result.ok);
    CHECK(t.result.physical);
    CHECK(t.result.failure.find("physical instability") == 0);
    CHECK(t.result.failure.find("buckling load") != std::string::npos);
    CHECK(t.result.failure.find("at t = ") != std::string::npos);
    CHECK(t.result.t_end > 4.5);  // measured 4.963 s with either method
    CHECK(t.result.t_end < 5.5);
    for (double w : t.tip) CHECK(std::isfinite(w));
  }
  // The same column below its buckling load (10 kg) stands.
  const test::Trace ok = test::run_trace(load_case(stress("column_beyond_buckling"), {"beam.end_mass=10", "duration=5"}));
  CHECK(ok.result.ok);
  CHECK(ok.result.buckling_ratio < 1.0);
}

TEST_CASE("stress: numerical failure is told apart from physics") {
  // dopri5 with a step budget far too small: the axial load is harmless, so it is numerical.
  const test::Trace t = test::run_trace(load_case(test::repo_path("cases/fig04_deploy.json"),
                                                  {"solver.method=dopri5", "solver.max_steps=100"}));
  CHECK_FALSE(t.result.ok);
  CHECK_FALSE(t.result.physical);
  CHECK(t.result.failure.find("numerical failure") == 0);
  CHECK(t.result.failure.find("at t = ") != std::string::npos);
}

TEST_CASE("stress: spin-up through a full turn, steady spin at the first natural frequency") {
  const double a = disagreement(stress("spin_up_full_turn"), {"solver.dt=2.5e-4"});
  const double b = disagreement(stress("steady_spin_resonance"), {"solver.dt=2.5e-4"});
  INFO("spin-up " << a << ", steady spin " << b);
  CHECK(a < 5e-5);  // measured 1.3e-5
  CHECK(b < 5e-3);  // measured 2.5e-3
}

TEST_CASE("stress: n from 4 to 256 elements and end masses from 0 to 100 kg run clean") {
  // The coarser meshes against n = 256: max |tip difference| / peak, its
  // peak, and the difference falling with n. Measured: n = 4 3.4e-2 (peak
  // 1.1% off), 16 1.4e-3 (6.1e-4), 64 1.1e-4 (1.2e-6).
  const std::map<int, double> mesh_tol = {{4, 0.1}, {16, 5e-3}, {64, 4e-4}};
  auto trace_at = [](int n) {
    return test::run_trace(load_case(test::repo_path("cases/fig07_deploy_rotate.json"),
                                     {"beam.elements=" + std::to_string(n), "formulation=consistent"}));
  };
  const test::Trace fine = trace_at(256);
  REQUIRE(fine.result.ok);
  double prev = 1.0;
  for (int n : {4, 16, 64}) {
    const test::Trace t = trace_at(n);
    REQUIRE(t.result.ok);
    REQUIRE(t.tip.size() == fine.tip.size());
    const double d = test::max_diff(t.tip, fine.tip) / fine.peak(), dp = std::abs(t.peak() / fine.peak() - 1.0);
    INFO("n = " << n << ": against n = 256 " << d << " of peak, peak " << t.peak() << " m (rel " << dp << ")");
    CHECK(d < mesh_tol.at(n));
    CHECK(dp <= d);
    CHECK(d < prev);
    prev = d;
  }
  // Measured 3.1e-4 (0 kg), 2.2e-6 (10 kg), 3.7e-7 (100 kg).
  const std::map<double, double> mass_tol = {{0.0, 1e-3}, {10.0, 1e-5}, {100.0, 2e-6}};
  for (const auto& entry : mass_tol) {
    const double me = entry.first, tol = entry.second;  // not a structured binding: INFO captures it
    const std::string s = "beam.end_mass=" + std::to_string(me);
    const double d = disagreement(test::repo_path("cases/fig06_deploy_endmass.json"), {s, "solver.dt=1e-4"});
    INFO("end mass " << me << " kg: disagreement " << d);
    CHECK(d < tol);
  }
}

TEST_CASE("stress: 1000 s free vibration - energy drift per period") {
  const Model m = load_case(stress("free_vibration_1000s"), {"solver.method=generalized_alpha", "solver.rho_inf=1"});
  const double period = 2 * M_PI / 14.905;  // first mode, `info`
  for (std::string rho : {"1", "0.9"}) {
    const test::Trace t = test::run_trace(load_case(stress("free_vibration_1000s"), {"solver.method=generalized_alpha", "solver.rho_inf=" + rho}), 0.1, true);
    REQUIRE(t.result.ok);
    const double periods = m.duration / period;
    const double change = (t.energy.back() / t.energy.front() - 1.0) / periods;  // signed
    double growth = 0.0;  // largest rise above the initial energy, relative
    for (double e : t.energy) growth = std::max(growth, e / t.energy.front() - 1.0);
    INFO("generalized-alpha rho_inf = " << rho << ": relative energy change per period " << change
                                        << ", largest rise above E(0) " << growth);
    if (rho == "1") {
      CHECK(std::abs(change) < 2e-16);  // measured 2.2e-17 (round-off over 1e6 steps)
    } else {
      // rho_inf < 1 dissipates: the energy never rises above E(0) (measured
      // 0) and falls by a measured 1.37e-6 per period.
      CHECK(growth < 1e-14);
      CHECK(-change > 4e-7);
      CHECK(-change < 4e-6);
    }
  }
  const test::Trace d = test::run_trace(load_case(stress("free_vibration_1000s"), {"solver.method=dopri5", "duration=100"}), 0.1, true);
  REQUIRE(d.result.ok);
  const double drift = std::abs(d.energy.back() / d.energy.front() - 1.0) / (100.0 / period);
  INFO("dopri5 rtol 1e-6: relative energy change per period " << drift);
  CHECK(drift < 1e-6);  // measured 4.8e-7
}
