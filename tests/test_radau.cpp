// radau5 (core/radau.cpp): its banded pivoted solver against dense LU, its
// accuracy against the exact modal solution and a tight dopri5 run, the
// tolerance it keeps, and its L-stability on the stiff exit node.
#include <doctest/doctest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/band.hpp"
#include "core/convergence.hpp"
#include "core/modal.hpp"
#include "tests/support.hpp"

using namespace slidelink;

TEST_CASE("pivoted band LU solves like dense LU, also with zero diagonal entries (residual rel 1e-12)") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n : {1, 5, 18, 40, 97}) {
    const int kl = 11, ku = 11;
    PivotedBandMatrix B(n, kl, ku);
    B.reset(n);
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - kl); j <= std::min(n - 1, i + ku); ++j)
        B(i, j) = (i == j && i % 3 == 1) ? 0.0 : u(rng);  // zero pivots force row exchanges
    const Eigen::MatrixXd A = B.dense();
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) b[i] = u(rng);
    const Eigen::VectorXd x_ref = A.partialPivLu().solve(b);
    REQUIRE(B.factor());
    Eigen::VectorXd x = b;
    B.solve(x.data());
    INFO("n = " << n);
    CHECK((A * x - b).norm() <= 1e-12 * A.norm() * x.norm());
    CHECK((x - x_ref).norm() <= 1e-9 * x_ref.norm());
  }
}

TEST_CASE("radau5 against the exact modal solution of a 2 s free vibration: error within 20 rtol and falling faster than rtol") {
  // Measured (max |radau5 - exact| / peak, n = 4): rtol 1e-4: 6.5e-4, 1e-6: 3.5e-6, 1e-8: 1.7e-8.
  const Model base = load_case(test::repo_path("cases/stress/free_vibration_1000s.json"), {"duration=2"});
  std::string why;
  const auto ex = exact_lti_tip_trace(base, base.output_interval, &why);
  INFO(why);
  REQUIRE(ex.has_value());
  double prev = 1.0;
  for (double rtol : {1e-4, 1e-6, 1e-8}) {
    Model m = base;
    m.solver.method = Method::radau5, m.solver.rtol = rtol, m.solver.atol = 1e-3 * rtol;
    const TipTrace tr = tip_trace(m, m.output_interval);
    REQUIRE(tr.result.ok);
    const ErrorMetrics e = error_metrics(tr.tip, ex->tip);
    const double rel = e.max_abs / e.peak_ref;
    INFO("rtol " << rtol << ": max error / peak " << rel << " (" << tr.result.stats.steps << " steps)");
    CHECK(rel < 20.0 * rtol);
    CHECK(rel < prev / 100.0);  // measured ~200x per two decades: error ~ rtol^(5/4) (estimate of order 4 in h, method of order 5)
    prev = rel;
  }
}

TEST_CASE("radau5 at rtol 1e-8 agrees with dopri5 at rtol 1e-12 on fig04 (paper) and fig07 (consistent) within 3e-7 of peak") {
  // Measured: fig04 1.1e-7, fig07 8.6e-8.
  for (const char* c : {"cases/fig04_deploy.json", "cases/fig07_deploy_rotate.json"}) {
    const std::string form = std::string(c).find("fig07") != std::string::npos ? "consistent" : "paper";
    const Model r = load_case(test::repo_path(c), {"formulation=" + form, "solver.method=radau5", "solver.rtol=1e-8",
                                                   "solver.atol=1e-11"});
    const Model d = load_case(test::repo_path(c), {"formulation=" + form, "solver.method=dopri5", "solver.rtol=1e-12",
                                                   "solver.atol=1e-15"});
    const TipTrace a = tip_trace(r, r.output_interval), b = tip_trace(d, d.output_interval);
    REQUIRE(a.result.ok);
    REQUIRE(b.result.ok);
    const ErrorMetrics e = error_metrics(a.tip, b.tip);
    INFO(std::string(c) << " " << form << ": max difference / peak " << e.max_abs / e.peak_ref);
    CHECK(e.max_abs / e.peak_ref < 3e-7);
  }
}

TEST_CASE("radau5 is L-stable: the stiff exit node does not bound its step as it bounds dopri5's") {
  // Without the quasi-static rule the transition stiffness EI/eps^3 right
  // after a release puts an eigenvalue near 1e6 rad/s on the n = 4 mesh:
  // dopri5 must keep h |lambda| inside its stability region, radau5 only
  // follows accuracy. Measured on fig04 (error: max / peak against dopri5 at
  // rtol 1e-9): dopri5 rtol 1e-3: 23832 steps, 1.3e-3 (rtol 1e-2: blows up at
  // t = 0.017 s); radau5 rtol 1e-4: 1259 steps, 7.0e-4; rtol 1e-2: 78 steps, 2.9e-2.
  auto with = [](const char* method, double rtol) {
    char rt[48], at[48];
    std::snprintf(rt, sizeof rt, "solver.rtol=%g", rtol);
    std::snprintf(at, sizeof at, "solver.atol=%g", 1e-3 * rtol);
    return tip_trace(load_case(test::repo_path("cases/fig04_deploy.json"),
                               {"solver.quasi_static_length=0", std::string("solver.method=") + method, rt, at}),
                     0.005);
  };
  const TipTrace ref = with("dopri5", 1e-9);
  REQUIRE(ref.result.ok);
  const TipTrace r3 = with("radau5", 1e-4), d3 = with("dopri5", 1e-3), r2 = with("radau5", 1e-2), d2 = with("dopri5", 1e-2);
  REQUIRE(r3.result.ok);
  REQUIRE(d3.result.ok);
  REQUIRE(r2.result.ok);
  const double er3 = error_metrics(r3.tip, ref.tip).max_abs / ref.peak();
  const double ed3 = error_metrics(d3.tip, ref.tip).max_abs / ref.peak();
  const double er2 = error_metrics(r2.tip, ref.tip).max_abs / ref.peak();
  INFO("radau5 rtol 1e-4: " << r3.result.stats.steps << " steps, error " << er3 << "; dopri5 rtol 1e-3: "
                            << d3.result.stats.steps << " steps, error " << ed3);
  INFO("rtol 1e-2: radau5 " << r2.result.stats.steps << " steps, error " << er2 << "; dopri5 "
                            << (d2.result.ok ? "ok" : d2.result.failure));
  CHECK(5 * r3.result.stats.steps < d3.result.stats.steps);
  CHECK(er3 < ed3);
  CHECK(er2 < 5e-2);
  CHECK(r2.result.stats.steps < 500);
  CHECK((!d2.result.ok || d2.result.stats.steps > 10 * r2.result.stats.steps));
}
