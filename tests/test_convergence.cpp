// Convergence tools (core/convergence.hpp): orders and Richardson on synthetic
// sequences (exact), and on real runs against finer references.
#include <doctest/doctest.h>

#include <cmath>

#include "core/convergence.hpp"
#include "tests/support.hpp"

using namespace slidelink;

TEST_CASE("observed and fitted order are exact on a synthetic sequence e = C h^p (rel 1e-12)") {
  for (double p : {1.0, 2.0, 4.0, 5.5})
    for (double r : {2.0, 3.0}) {
      const double C = 0.37;
      std::vector<double> h, e;
      for (int k = 0; k < 5; ++k) h.push_back(0.1 / std::pow(r, k)), e.push_back(C * std::pow(h.back(), p));
      for (int k = 0; k + 1 < 5; ++k) CHECK(observed_order(e[k], e[k + 1], r) == doctest::Approx(p).epsilon(1e-12));
      CHECK(fitted_order(h, e) == doctest::Approx(p).epsilon(1e-12));
    }
  CHECK(std::isnan(observed_order(0.0, 1e-3)));
  CHECK(std::isnan(observed_order(1e-3, -1.0)));
  CHECK(std::isnan(fitted_order({0.1}, {1e-3})));
}

TEST_CASE("Richardson on u(h) = u* + C h^p: extrapolated value and both error estimates exact (rel 1e-10)") {
  const double p = 2.0, r = 2.0, h = 0.01;
  std::vector<double> ustar = {1.0, -0.5, 2e-3, 0.0}, coarse, fine;
  for (size_t i = 0; i < ustar.size(); ++i) {
    const double C = 1.0 + static_cast<double>(i);
    coarse.push_back(ustar[i] + C * std::pow(h, p));
    fine.push_back(ustar[i] + C * std::pow(h / r, p));
  }
  const std::vector<double> x = richardson_extrapolate(coarse, fine, p, r);
  for (size_t i = 0; i < x.size(); ++i) CHECK(x[i] == doctest::Approx(ustar[i]).epsilon(1e-10).scale(1.0));
  // Errors of the last component (C = 4): coarse 4 h^2, fine 4 (h/2)^2.
  const double d = std::abs(coarse[3] - fine[3]);
  CHECK(richardson_error_coarse(d, p, r) == doctest::Approx(4 * h * h).epsilon(1e-10));
  CHECK(richardson_error_fine(d, p, r) == doctest::Approx(h * h).epsilon(1e-10));
  CHECK(std::isnan(richardson_error_fine(d, std::nan(""), r)));
}

TEST_CASE("error metrics: max, rms and peak of a known difference, and a size mismatch throws") {
  const ErrorMetrics e = error_metrics({1.0, 2.0, 3.0, 4.0}, {1.0, 1.0, 5.0, 4.0});
  CHECK(e.max_abs == 2.0);
  CHECK(e.rms == doctest::Approx(std::sqrt(5.0 / 4.0)));
  CHECK(e.peak_ref == 5.0);
  CHECK_THROWS_AS(error_metrics({1.0}, {1.0, 2.0}), std::invalid_argument);
  CHECK_THROWS_AS(error_metrics({}, {}), std::invalid_argument);
}

TEST_CASE("fig07 consistent: Richardson estimate of the n = 16 error is within a factor 2 of its error against n = 64") {
  // Same time step for every n (its error is nearly n-independent and cancels
  // in the differences); order from n = 8, 16, 32, estimate from (16, 32).
  const std::string path = test::repo_path("cases/fig07_deploy_rotate.json");
  auto model_at = [&](int n) {
    return load_case(path, {"formulation=consistent", "solver.method=generalized_alpha", "solver.dt=5e-4",
                            "beam.elements=" + std::to_string(n)});
  };
  const MeshStudy st = mesh_study(model_at, {8, 16, 32, 64}, 0.005);
  REQUIRE(st.ok);
  REQUIRE(st.levels.size() == 4);
  const MeshLevel& l16 = st.levels[1];
  INFO("n=16: true " << l16.vs_finest.max_abs << " m, Richardson " << l16.richardson_max << " m, order (8,16,32) "
                     << st.levels[0].order_max);
  CHECK(st.levels[0].order_max > 1.5);  // deploying beam: ~2 (the moving exit limits the Hermite order)
  CHECK(st.levels[0].order_max < 4.5);
  const double ratio = l16.richardson_max / l16.vs_finest.max_abs;
  CHECK(ratio > 0.5);
  CHECK(ratio < 2.0);
  // The errors shrink with n and the finest level's estimated remaining error is below the n = 32 error.
  CHECK(st.levels[0].vs_finest.max_abs > l16.vs_finest.max_abs);
  CHECK(l16.vs_finest.max_abs > st.levels[2].vs_finest.max_abs);
  CHECK(st.remaining_max < st.levels[2].vs_finest.max_abs);
}

TEST_CASE("estimate_errors on fig04 (n = 4, dt = 1e-3): time estimate within a factor 3 of the error against dopri5 "
          "rtol 1e-10, discretisation estimate within a factor 2 of the error against n = 64") {
  const std::string path = test::repo_path("cases/fig04_deploy.json");
  const Model m = load_case(path, {"solver.method=generalized_alpha", "solver.dt=1e-3"});
  const double cpu0 = cpu_ms();
  const ErrorEstimate e = estimate_errors(m);
  const double cpu = cpu_ms() - cpu0;
  REQUIRE(e.ok);
  INFO(describe(e));
  const TipTrace run = tip_trace(m, m.output_interval);
  const TipTrace tref = tip_trace(load_case(path, {"solver.method=dopri5", "solver.rtol=1e-10", "solver.atol=1e-13"}),
                                  m.output_interval);
  const TipTrace sref = tip_trace(with_elements(m, 64), m.output_interval);
  REQUIRE(tref.result.ok);
  REQUIRE(sref.result.ok);
  const double t_true = error_metrics(run.tip, tref.tip).max_abs;
  const double s_true = error_metrics(run.tip, sref.tip).max_abs;
  INFO("time: true " << t_true << " estimate " << e.time_max << "; space: true " << s_true << " estimate " << e.space_max);
  CHECK(e.time_max > t_true / 3);
  CHECK(e.time_max < t_true * 3);
  CHECK(e.space_max > s_true / 2);
  CHECK(e.space_max < s_true * 2);
  // The reported CPU times are the call's own: the run and the extra runs
  // take all of it, and the extra runs (2n, 4n, the tighter time run) cost
  // several runs. Measured: run 2.3 ms, extra runs 23.3 ms (10x), 97% of the call's 26.4 ms.
  INFO("CPU: run " << e.run_cpu_ms << " ms, extra runs " << e.estimate_cpu_ms << " ms, the call " << cpu << " ms");
  CHECK(e.run_cpu_ms + e.estimate_cpu_ms <= cpu * 1.0001 + 0.01);
  CHECK(e.run_cpu_ms + e.estimate_cpu_ms > 0.8 * cpu);
  CHECK(e.estimate_cpu_ms > 3.0 * e.run_cpu_ms);
  CHECK(e.estimate_cpu_ms < 30.0 * e.run_cpu_ms);
}
