// radau5 and radau9 (core/radau.cpp): the banded pivoted solver against
// dense LU, the tableaus against closed forms, accuracy against the exact
// modal solution and a tight dopri5 run, the transformed Newton stage solve
// (with and without its first-node correction) against the coupled
// direct one, and L-stability on the stiff exit node.
#include <doctest/doctest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "core/band.hpp"
#include "core/convergence.hpp"
#include "core/modal.hpp"
#include "core/radau_tableau.hpp"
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

TEST_CASE("band LU without pivoting, real and complex: solve, solve_together and subtract_products against dense algebra (rel 1e-12)") {
  using cd = std::complex<double>;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr int p = BandMatrix::p;
  for (int n : {1, 2, 3, 4, 5, 6, 7, 9, 40}) {
    INFO("n = " << n);
    BandMatrix E(n), A(n), B(n), C(n);
    ComplexBandMatrix Z[2] = {ComplexBandMatrix(n), ComplexBandMatrix(n)};
    for (BandMatrix* X : {&E, &A, &B, &C}) X->reset(n);
    for (ComplexBandMatrix& X : Z) X.reset(n);
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - p); j <= std::min(n - 1, i + p); ++j) {
        const double dom = i == j ? 8.0 : 0.0;  // diagonally dominant: no pivoting needed
        E(i, j) = dom + u(rng), A(i, j) = u(rng), B(i, j) = u(rng), C(i, j) = u(rng);
        for (ComplexBandMatrix& X : Z) X(i, j) = cd(dom + u(rng), (i == j ? 3.0 : 0.0) + u(rng));
      }
    const Eigen::MatrixXd Ed = E.dense();
    const Eigen::MatrixXcd Zd[2] = {Z[0].dense(), Z[1].dense()};
    Eigen::VectorXd x(n), f(n), xa(n), xb(n), xc(n);
    Eigen::VectorXcd y[2] = {Eigen::VectorXcd(n), Eigen::VectorXcd(n)};
    for (int i = 0; i < n; ++i) {
      x[i] = u(rng), f[i] = u(rng), xa[i] = u(rng), xb[i] = u(rng), xc[i] = u(rng);
      for (auto& v : y) v[i] = cd(u(rng), u(rng));
    }
    // r = f - A xa - B xb (- C xc)
    Eigen::VectorXd r(n);
    const Eigen::VectorXd r2 = f - A.dense() * xa - B.dense() * xb, r3 = r2 - C.dense() * xc;
    subtract_products(A, xa.data(), B, xb.data(), &C, xc.data(), f.data(), r.data());
    CHECK((r - r3).norm() <= 1e-12 * r3.norm());
    subtract_products(A, xa.data(), B, xb.data(), nullptr, xc.data(), f.data(), r.data());
    CHECK((r - r2).norm() <= 1e-12 * r2.norm());

    REQUIRE(E.factor());
    for (ComplexBandMatrix& X : Z) REQUIRE(X.factor());
    Eigen::VectorXd xs = x;
    E.solve(xs.data());
    CHECK((Ed * xs - x).norm() <= 1e-12 * Ed.norm() * xs.norm());
    Eigen::VectorXcd ys[2] = {y[0], y[1]};
    for (int k = 0; k < 2; ++k) {
      Z[k].solve(ys[k].data());
      CHECK((Zd[k] * ys[k] - y[k]).norm() <= 1e-12 * Zd[k].norm() * ys[k].norm());
    }
    for (int nc : {0, 1, 2}) {  // together: the same numbers as one by one
      Eigen::VectorXd xt = x;
      Eigen::VectorXcd yt[2] = {y[0], y[1]};
      cd* yp[2] = {yt[0].data(), yt[1].data()};
      solve_together(E, xt.data(), Z, yp, nc);
      CHECK(xt == xs);
      for (int k = 0; k < nc; ++k) CHECK(yt[k] == ys[k]);
    }
  }
}

TEST_CASE("Radau IIA tableaus from their definition: S = 3 equals RADAU5's closed forms, S = 5 has order 9 and a = V diag(lambda) V^-1") {
  const double s6 = std::sqrt(6.0);
  const Tableau<3> t3;
  const double c[3] = {(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0};
  const double a[3][3] = {{(88.0 - 7.0 * s6) / 360.0, (296.0 - 169.0 * s6) / 1800.0, (-2.0 + 3.0 * s6) / 225.0},
                          {(296.0 + 169.0 * s6) / 1800.0, (88.0 + 7.0 * s6) / 360.0, (-2.0 - 3.0 * s6) / 225.0},
                          {(16.0 - s6) / 36.0, (16.0 + s6) / 36.0, 1.0 / 9.0}};
  const double dd[3] = {-(13.0 + 7.0 * s6) / 3.0, (-13.0 + 7.0 * s6) / 3.0, -1.0 / 3.0};
  for (int i = 0; i < 3; ++i) {
    CHECK(t3.c[i] == doctest::Approx(c[i]).epsilon(1e-14));
    CHECK(t3.dd[i] == doctest::Approx(dd[i]).epsilon(1e-12));
    for (int j = 0; j < 3; ++j) CHECK(t3.a[i][j] == doctest::Approx(a[i][j]).epsilon(1e-13));
  }
  CHECK(t3.u1 == doctest::Approx(30.0 / (6.0 + std::cbrt(81.0) - std::cbrt(9.0))).epsilon(1e-13));
  // a^-1's complex pair (RADAU5's alpha +- i beta) and the sign convention Im(1 / lambda) > 0.
  const std::complex<double> inv = 1.0 / t3.lam[1];
  CHECK(inv.real() == doctest::Approx(2.681082873627752).epsilon(1e-12));
  CHECK(inv.imag() == doctest::Approx(3.050430199247411).epsilon(1e-12));

  const Tableau<5> t5;
  // Order 2S - 1 = 9: b = last row of a integrates t^k exactly for k <= 8.
  for (int k = 0; k <= 8; ++k) {
    double q = 0.0;
    for (int j = 0; j < 5; ++j) q += t5.a[4][j] * std::pow(t5.c[j], k);
    CHECK(q == doctest::Approx(1.0 / (k + 1)).epsilon(1e-13));
  }
  // The kept eigenpairs reproduce a applied to any vector.
  for (int j = 0; j < 5; ++j) {  // a e_j = sum_k w_k Re(V_k lambda_k Vi_kj), w = 1 (real), 2 (pairs)
    for (int i = 0; i < 5; ++i) {
      double aij = (t5.V[i][0] * t5.lam[0] * t5.Vi[0][j]).real();
      for (int k = 1; k < 3; ++k) aij += 2.0 * (t5.V[i][k] * t5.lam[k] * t5.Vi[k][j]).real();
      CHECK(aij == doctest::Approx(t5.a[i][j]).epsilon(1e-11));
    }
  }
  CHECK(std::abs(t5.V[0][0].imag()) + std::abs(t5.Vi[0][0].imag()) < 1e-14);
  for (int k = 1; k < 3; ++k) CHECK((1.0 / t5.lam[k]).imag() > 0.0);
}

TEST_CASE("radau5 and radau9 against the exact modal solution of a 2 s free vibration: error within a measured multiple of rtol and falling faster than rtol") {
  // Measured (max |error| / peak, n = 4) at rtol 1e-4 / 1e-6 / 1e-8:
  // radau5 6.5e-4, 3.5e-6, 1.7e-8 (1351, 4409, 13286 steps);
  // radau9 6.3e-5, 6.9e-8, 9.6e-10 (614, 1339, 2725 steps). Bounds, as
  // multiples of rtol, about 3x those.
  const std::map<std::string, std::vector<double>> tol = {{"radau5", {20.0, 10.0, 5.0}}, {"radau9", {2.0, 0.25, 0.3}}};
  const std::string path = test::repo_path("cases/stress/free_vibration_1000s.json");
  const Model base = load_case(path, {"duration=2"});
  std::string why;
  const auto ex = exact_lti_tip_trace(base, base.output_interval, &why);
  INFO(why);
  REQUIRE(ex.has_value());
  for (const std::string method : {"radau5", "radau9"}) {
    double prev = 1.0;
    for (int level = 0; level < 3; ++level) {
      const double rtol = std::pow(10.0, -4 - 2 * level);
      char rt[48], at[48];
      std::snprintf(rt, sizeof rt, "solver.rtol=%g", rtol);
      std::snprintf(at, sizeof at, "solver.atol=%g", 1e-3 * rtol);
      const Model m = load_case(path, {"duration=2", "solver.method=" + method, rt, at});
      const TipTrace tr = tip_trace(m, m.output_interval);
      REQUIRE(tr.result.ok);
      const ErrorMetrics e = error_metrics(tr.tip, ex->tip);
      const double rel = e.max_abs / e.peak_ref;
      INFO(method << " rtol " << rtol << ": max error / peak " << rel << " (" << tr.result.stats.steps
                             << " steps)");
      CHECK(rel < tol.at(method)[level] * rtol);
      // radau5 ~200x per two decades: error ~ rtol^(5/4) (estimate of order 4
      // in h, method of order 5); radau9 900x, then 72x.
      CHECK(rel < prev / (method == "radau5" ? 100.0 : 30.0));
      prev = rel;
    }
  }
}

TEST_CASE("radau5 and radau9 at rtol 1e-8 agree with dopri5 at rtol 1e-12 on fig04 (paper) and fig07 (consistent) within 3e-7 of peak") {
  // Measured: radau5 fig04 8.2e-8, fig07 3.2e-8; radau9 6.9e-8, 1.2e-8.
  const std::map<std::string, double> tol = {{"radau5 fig04", 3e-7}, {"radau9 fig04", 3e-7},
                                             {"radau5 fig07", 1.5e-7}, {"radau9 fig07", 5e-8}};
  for (const std::string c : {"cases/fig04_deploy.json", "cases/fig07_deploy_rotate.json"}) {
    const std::string form = c.find("fig07") != std::string::npos ? "consistent" : "paper";
    const Model d = load_case(test::repo_path(c), {"formulation=" + form, "solver.method=dopri5", "solver.rtol=1e-12",
                                                   "solver.atol=1e-15"});
    const TipTrace b = tip_trace(d, d.output_interval);
    REQUIRE(b.result.ok);
    for (const std::string method : {"radau5", "radau9"}) {
      const Model r = load_case(test::repo_path(c), {"formulation=" + form, "solver.method=" + method,
                                                     "solver.rtol=1e-8", "solver.atol=1e-11"});
      const TipTrace a = tip_trace(r, r.output_interval);
      REQUIRE(a.result.ok);
      const ErrorMetrics e = error_metrics(a.tip, b.tip);
      INFO(method << " " << c << " " << form << ": max difference / peak " << e.max_abs / e.peak_ref);
      CHECK(e.max_abs / e.peak_ref < tol.at(method + (form == "paper" ? " fig04" : " fig07")));
    }
  }
}

TEST_CASE("radau stage solves: transformed (with the first-node correction), uncorrected and coupled agree, and the uncorrected sweeps fall back on the stiff exit node") {
  // fig07 (consistent, rotating, end mass-free; time-varying M, K) and
  // fig04 without the quasi-static rule (the stiff exit node: without the
  // correction the sweeps contract too slowly right after a release and the
  // step goes direct; with it they do not). Measured differences from the
  // coupled solve, transformed / uncorrected, of peak: radau5 fig07 9.4e-10 /
  // 1.8e-9, fig04 3.0e-9 / 1.2e-8; radau9 fig07 2.8e-9 / 7.6e-9, fig04 3.4e-9 / 6.0e-9.
  const std::map<std::string, std::pair<double, double>> tol = {
      {"radau5 fig07", {5e-9, 1e-8}}, {"radau5 fig04", {1.5e-8, 5e-8}},
      {"radau9 fig07", {1.5e-8, 3e-8}}, {"radau9 fig04", {1.5e-8, 3e-8}}};
  for (const std::string method : {"radau5", "radau9"})
    for (const std::string c : {"cases/fig07_deploy_rotate.json", "cases/fig04_deploy.json"}) {
      const bool fig04 = c.find("fig04") != std::string::npos;
      const std::vector<std::string> base = {"solver.method=" + method, "solver.rtol=1e-6", "solver.atol=1e-9",
                                             std::string("solver.quasi_static_length=") + (fig04 ? "0" : "-1")};
      auto with = [&](const char* how) {
        auto s = base;
        s.push_back(std::string("solver.stage_solve=") + how);
        return tip_trace(load_case(test::repo_path(c), s), 0.005);
      };
      const TipTrace tr = with("transformed"), un = with("uncorrected"), co = with("coupled");
      REQUIRE(tr.result.ok);
      REQUIRE(un.result.ok);
      REQUIRE(co.result.ok);
      const double d = error_metrics(tr.tip, co.tip).max_abs / co.peak();
      const double du = error_metrics(un.tip, co.tip).max_abs / co.peak();
      const RunStats &st = tr.result.stats, &su = un.result.stats, &sc = co.result.stats;
      INFO(method << " " << c << ": transformed " << st.steps << " steps, " << st.newton_iters << " sweeps, "
                  << st.direct_solves << " direct; uncorrected " << su.steps << " steps, " << su.newton_iters
                  << " sweeps, " << su.direct_solves << " direct; coupled " << sc.steps << " steps; difference "
                  << d << ", uncorrected " << du << " of peak");
      CHECK(sc.direct_solves == sc.steps + sc.rejected);
      CHECK(sc.newton_iters == 0);
      const auto [d_tol, du_tol] = tol.at(method + (fig04 ? " fig04" : " fig07"));
      CHECK(d < d_tol);
      CHECK(du < du_tol);
      if (fig04) {
        CHECK(su.direct_solves > 0);   // measured 4 (radau5), 19 (radau9)
        CHECK(st.direct_solves == 0);
        CHECK(st.newton_iters < su.newton_iters);
      }
    }
}

TEST_CASE("radau9's first-node correction keeps a fine deploying mesh off the direct solve (fig13, consistent, n = 64)") {
  // The transition element's free length moves through a whole element
  // length every ~0.1 s at n = 64, and its stiffness with it, so the
  // step-end matrices miss the first node's stage matrices by up to x60
  // over a step: without the correction 460 of 1661 steps fell back to the
  // coupled solve (581 of 823 at n = 256, where it made the run 2x slower).
  auto with = [](const char* how) {
    return tip_trace(load_case(test::repo_path("cases/fig13_config2_forward.json"),
                               {"beam.elements=64", "formulation=consistent", "solver.method=radau9",
                                std::string("solver.stage_solve=") + how}),
                     0.005);
  };
  const TipTrace tr = with("transformed"), un = with("uncorrected"), co = with("coupled");
  REQUIRE(tr.result.ok);
  REQUIRE(un.result.ok);
  REQUIRE(co.result.ok);
  const RunStats &st = tr.result.stats, &su = un.result.stats;
  const double d = error_metrics(tr.tip, co.tip).max_abs / co.peak(), du = error_metrics(un.tip, co.tip).max_abs / co.peak();
  INFO("transformed " << st.steps << " steps, " << st.newton_iters << " sweeps, " << st.direct_solves
                      << " direct; uncorrected " << su.steps << " steps, " << su.newton_iters << " sweeps, "
                      << su.direct_solves << " direct; coupled " << co.result.stats.steps << " steps; against it "
                      << d << ", uncorrected " << du << " of peak");
  CHECK(su.direct_solves > su.steps / 5);
  CHECK(st.direct_solves == 0);
  CHECK(st.newton_iters < su.newton_iters);
  // Measured 1.9e-8 and 1.7e-8. Before segments ended at the end of the
  // motion (t = 4 s) the runs stepped across that kink each at its own
  // steps and differed there by 6.4e-7 and 3.4e-7.
  CHECK(d < 1e-7);
  CHECK(du < 1e-7);
}

TEST_CASE("radau9 ends a segment where the motion stops: no error jump at the kink (fig13 with end mass, n = 4, against rtol 1e-10)") {
  // The cycloidal profiles end at t = 4 s, where the third derivative of
  // the joint values (and so the rate of the inertial forcing) jumps; a
  // step across it is not of the method's order there.
  const std::string path = test::repo_path("cases/fig13_config2_forward_endmass.json");
  const Model m = load_case(path, {"beam.elements=4"});
  REQUIRE(m.profile_breaks == std::vector<double>{4.0});
  const Model tight = load_case(path, {"beam.elements=4", "solver.rtol=1e-10", "solver.atol=1e-13"});
  const TipTrace run = tip_trace(m, 0.005), ref = tip_trace(tight, 0.005);
  REQUIRE(run.result.ok);
  REQUIRE(ref.result.ok);
  CHECK(run.result.stats.segments == static_cast<int>(m.segment_ends.size()) + 1);
  double before = 0.0, after = 0.0;
  for (size_t i = 0; i < run.t.size(); ++i) {
    const double e = std::abs(run.tip[i] - ref.tip[i]) / ref.peak();
    (run.t[i] <= 4.0 ? before : after) = std::max(run.t[i] <= 4.0 ? before : after, e);
  }
  INFO("max error / peak up to 4 s " << before << ", after " << after);
  CHECK(before < 2e-7);
  // Measured 4.0e-8 and 4.1e-8; stepping across t = 4 s it was 2.3e-7 after.
  CHECK(after < 2.0 * before);
}

TEST_CASE("radau5 and radau9 are L-stable: the stiff exit node does not bound their step as it bounds dopri5's") {
  // Without the quasi-static rule the transition stiffness EI/eps^3 right
  // after a release puts an eigenvalue near 1e6 rad/s on the n = 4 mesh:
  // dopri5 must keep h |lambda| inside its stability region, radau5 only
  // follows accuracy. Measured on fig04 (error: max / peak against dopri5 at
  // rtol 1e-9): dopri5 rtol 1e-3: 23832 steps, 1.3e-3 (rtol 1e-2: blows up at
  // t = 0.017 s); radau5 rtol 1e-4: 1259 steps, 7.0e-4; rtol 1e-2: 78 steps,
  // 2.9e-2; radau9 rtol 1e-4: 1200 steps, 6.7e-5; rtol 1e-2: 88 steps, 5.1e-3.
  auto with = [](const std::string& method, double rtol) {
    char rt[48], at[48];
    std::snprintf(rt, sizeof rt, "solver.rtol=%g", rtol);
    std::snprintf(at, sizeof at, "solver.atol=%g", 1e-3 * rtol);
    return tip_trace(load_case(test::repo_path("cases/fig04_deploy.json"),
                               {"solver.quasi_static_length=0", "solver.method=" + method, rt, at}),
                     0.005);
  };
  const TipTrace ref = with("dopri5", 1e-9);
  REQUIRE(ref.result.ok);
  const TipTrace d3 = with("dopri5", 1e-3), d2 = with("dopri5", 1e-2);
  REQUIRE(d3.result.ok);
  const double ed3 = error_metrics(d3.tip, ref.tip).max_abs / ref.peak();
  for (const std::string method : {"radau5", "radau9"}) {
    const TipTrace r3 = with(method, 1e-4), r2 = with(method, 1e-2);
    REQUIRE(r3.result.ok);
    REQUIRE(r2.result.ok);
    const double er3 = error_metrics(r3.tip, ref.tip).max_abs / ref.peak();
    const double er2 = error_metrics(r2.tip, ref.tip).max_abs / ref.peak();
    INFO(method << " rtol 1e-4: " << r3.result.stats.steps << " steps, error " << er3
                             << "; dopri5 rtol 1e-3: " << d3.result.stats.steps << " steps, error " << ed3);
    INFO("rtol 1e-2: " << method << " " << r2.result.stats.steps << " steps, error " << er2 << "; dopri5 "
                       << (d2.result.ok ? "ok" : d2.result.failure));
    CHECK(5 * r3.result.stats.steps < d3.result.stats.steps);
    CHECK(er3 < ed3);
    CHECK(er2 < (method == "radau5" ? 5e-2 : 2e-2));  // measured 2.9e-2, 5.4e-3
    CHECK(r2.result.stats.steps < 250);                 // measured 78, 85
    CHECK((!d2.result.ok || d2.result.stats.steps > 10 * r2.result.stats.steps));
  }
}
