// The shipped gravity cases (cases/gravity/) against known answers:
//  - a cantilever held horizontal under its weight and an end mass settles
//    (generalized-alpha, rho_inf = 0, steps far beyond its periods) on the
//    static sag rho g L^4 / (8 EI) + m_e g L^3 / (3 EI), which Hermite
//    elements give exactly at the nodes; its torques are the weights'
//    moments less the second-order pull-back of the bent beam,
//    g int rho delta, delta = 1/2 int w'^2, on the analytic static shape;
//  - Fig. 13's manoeuvre in a vertical plane: the energy, gravity's
//    potential included, changes by the joints' work, and the FE forces agree
//    with the spectral reference's.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "core/convergence.hpp"
#include "core/load.hpp"
#include "tests/support.hpp"

using namespace slidelink;

TEST_CASE("gravity, held cantilever with end mass: the static sag and the joint torques of the bent beam (1e-7)") {
  const Model m = load_case(test::repo_path("cases/gravity/cantilever_endmass.json"));
  Sample last{};
  double tip = 0.0;
  REQUIRE(simulate(m, m.output_interval, [&](const Sample& s) { last = s, tip = s.tip_deflection; }).ok);
  const double rho = 4.015, g = 9.81, L = 2.7, EI = 7566.5, me = 2.0, Lh = 0.2, Lt = 3.6, q = rho * g, P = me * g;
  CHECK(tip == doctest::Approx(-(q * L * L * L * L / (8 * EI) + P * L * L * L / (3 * EI))).epsilon(1e-7));
  // delta(x) = 1/2 int_0^x w'^2 of the analytic shape, by Simpson's rule on 2000 intervals.
  auto slope = [&](double x) { return q * x * (3 * L * L - 3 * L * x + x * x) / (6 * EI) + P * x * (2 * L - x) / (2 * EI); };
  const int N = 2000;
  const double h = L / N;
  std::vector<double> delta(N + 1, 0.0);
  for (int i = 0; i < N; ++i) {
    const double a = slope(i * h), b = slope((i + 0.5) * h), c = slope((i + 1) * h);
    delta[i + 1] = delta[i] + 0.5 * h / 6 * (a * a + 4 * b * b + c * c);
  }
  double int_delta = 0.0;
  for (int i = 0; i < N; ++i) int_delta += 0.5 * h * (delta[i] + delta[i + 1]);
  const double S = Lh + L - Lt, Se = S + Lt;
  const double torque2 = g * (rho * (Se * Se - S * S) / 2 + me * Se) - g * (rho * int_delta + me * delta[N]);
  const double torque1 = torque2 + g * 1.0 * (rho * Lt + me + 5.0) + 3.0 * g * 0.5;  // shoulder 1 m, hub 5 kg, its own 3 kg
  MESSAGE("tip " << tip << ", torque2 " << last.joints.torque2 << " (known " << torque2 << "), torque1 "
                 << last.joints.torque1 << " (known " << torque1 << ")");
  CHECK(last.joints.torque2 == doctest::Approx(torque2).epsilon(1e-7));  // measured 1.0e-8
  CHECK(last.joints.torque1 == doctest::Approx(torque1).epsilon(1e-7));
}

TEST_CASE("gravity, Fig. 13's manoeuvre in a vertical plane: energy with gravity's potential balances the joint work, and the FE forces approach the spectral reference's") {
  // The beam starts straight, out of equilibrium under its weight: its first accelerations reach every
  // mode, and the forces converge only about as 1/n (measured, worst column RMS of peak against the
  // spectral reference: 1.5e-2, 7.2e-3, 4.1e-3, 1.2e-3 at n = 8, 16, 32, 64; docs/joint-forces.md).
  const std::string file = test::repo_path("cases/gravity/fig13_vertical_endmass.json");
  struct Run {
    std::vector<double> E, W, f[3];
  };
  auto run = [](const Model& m) {
    Run r;
    REQUIRE(simulate(m, m.output_interval, [&](const Sample& s) {
              r.E.push_back(s.energy), r.W.push_back(s.joint_work);
              r.f[0].push_back(s.joints.torque1), r.f[1].push_back(s.joints.torque2), r.f[2].push_back(s.joints.slide_force);
            }).ok);
    return r;
  };
  const Run sp = run(load_case(file, {"beam.discretisation=spectral", "solver.rtol=1e-10"}));
  double rms_at[2][3] = {};
  for (int k = 0; k < 2; ++k) {
    const Run fe = run(load_case(file, {k == 0 ? "beam.elements=8" : "beam.elements=32"}));
    double work = 0.0, gap = 0.0;
    for (size_t i = 0; i < fe.E.size(); ++i)
      work = std::max(work, std::abs(fe.W[i])), gap = std::max(gap, std::abs(fe.E[i] - fe.E[0] - fe.W[i]));
    MESSAGE("n = " << (k == 0 ? 8 : 32) << ": joint work up to " << work << " J, |E - E0 - W| up to " << gap << " J");
    CHECK(work > 100.0);
    CHECK(gap < 1.5e-4 * work);  // measured 6.0e-5 of the work at n = 8 (mesh events and 5 ms quadrature)
    REQUIRE(sp.E.size() == fe.E.size());
    for (int j = 0; j < 3; ++j) {
      const ErrorMetrics e = error_metrics(fe.f[j], sp.f[j]);
      rms_at[k][j] = e.rms / e.peak_ref;
      MESSAGE("  column " << j << ": FE - spectral rms " << rms_at[k][j] << " of peak " << e.peak_ref);
    }
  }
  for (int j = 0; j < 3; ++j) {
    CHECK(rms_at[1][j] < 0.5 * rms_at[0][j]);
    CHECK(rms_at[1][j] < 6e-3);
  }
}
