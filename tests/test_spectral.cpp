// The spectral reference (core/spectral/): its basis and tableau against
// their defining properties, its equations against beam theory (frequencies,
// static loads), against the FE free segment where both span the same space,
// and the FE model converging to it (issue 12).
#include <doctest/doctest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <map>

#include "core/convergence.hpp"
#include "core/spectral/basis.hpp"
#include "core/spectral/collocation.hpp"
#include "core/spectral/galerkin.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace {
const std::vector<std::string> kSpectral = {"formulation=consistent", "beam.discretisation=spectral"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

double rms_of_peak(const std::vector<double>& a, const std::vector<double>& ref) {
  const ErrorMetrics e = error_metrics(a, ref);
  return e.rms / e.peak_ref;
}
}  // namespace

TEST_CASE("spectral basis: Gauss-Legendre exact to degree 2n-1, clamp at eta = 0, derivatives by differences, orthonormal curvatures") {
  for (int n : {1, 3, 8, 20}) {
    const spectral::Quadrature q = spectral::gauss_legendre(n);
    for (int d = 0; d < 2 * n; ++d) {
      double s = 0;
      for (size_t g = 0; g < q.x.size(); ++g) s += q.w[g] * std::pow(q.x[g], d);
      CHECK(s == doctest::Approx(1.0 / (d + 1)).epsilon(1e-13));
    }
  }
  const int P = 12;
  const spectral::BasisValues z = spectral::basis_at(P, 0.0);
  CHECK(z.phi.cwiseAbs().maxCoeff() < 1e-15);
  CHECK(z.d1.cwiseAbs().maxCoeff() < 1e-15);
  for (double e : {0.1, 0.5, 0.93}) {
    const double h = 1e-6;
    const spectral::BasisValues a = spectral::basis_at(P, e - h), b = spectral::basis_at(P, e + h),
                                c = spectral::basis_at(P, e);
    // Measured up to 1.0e-11 and 4.1e-10 (truncation and round-off of h = 1e-6).
    CHECK(((b.phi - a.phi) / (2 * h) - c.d1).cwiseAbs().maxCoeff() < 1e-10);
    CHECK(((b.d1 - a.d1) / (2 * h) - c.d2).cwiseAbs().maxCoeff() < 4e-9);
  }
  // int phi'' phi''^T = I with more points than the basis needs.
  const spectral::Quadrature q = spectral::gauss_legendre(P + 10);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(P, P);
  for (size_t g = 0; g < q.x.size(); ++g) {
    const spectral::BasisValues v = spectral::basis_at(P, q.x[g]);
    C += q.w[g] * v.d2 * v.d2.transpose();
  }
  CHECK((C - Eigen::MatrixXd::Identity(P, P)).cwiseAbs().maxCoeff() < 1e-13);
}

TEST_CASE("Radau IIA tableau: stage order s and quadrature order 2s-1, c_s = 1, embedded formula of order s") {
  for (int s : {1, 3, 5, 7}) {
    const spectral::RadauTableau t = spectral::radau_tableau(s);
    CHECK(t.c[s - 1] == 1.0);
    const Eigen::VectorXd b = t.A.row(s - 1).transpose();
    for (int k = 1; k <= s; ++k)
      for (int i = 0; i < s; ++i) {
        double sum = 0;
        for (int j = 0; j < s; ++j) sum += t.A(i, j) * std::pow(t.c[j], k - 1);
        CHECK(sum == doctest::Approx(std::pow(t.c[i], k) / k).epsilon(1e-12));
      }
    for (int k = 1; k <= 2 * s - 1; ++k) {
      double sum = 0;
      for (int i = 0; i < s; ++i) sum += b[i] * std::pow(t.c[i], k - 1);
      CHECK(sum == doctest::Approx(1.0 / k).epsilon(1e-11));
    }
    // b_hat = b + e with weight gamma0 on f(t0): exact for polynomials of degree < s.
    for (int k = 1; k <= s; ++k) {
      double sum = k == 1 ? t.gamma0 : 0.0;
      for (int i = 0; i < s; ++i) sum += (b[i] + t.e[i]) * std::pow(t.c[i], k - 1);
      CHECK(sum == doctest::Approx(1.0 / k).epsilon(1e-11));
    }
    CHECK(t.gamma0 > 0.0);
  }
}

namespace {
// Generalized eigenvalues of the spectral K, M at a held instant [rad/s].
Eigen::VectorXd spectral_frequencies(const Model& m) {
  const spectral::BasisIntegrals B = spectral::basis_integrals(m.beam.modes);
  spectral::System s(m.beam.modes);
  spectral::assemble(m, B, arm_kinematics(m, 0.0), s);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(s.K, s.M);
  return es.eigenvalues().cwiseSqrt();
}
}  // namespace

TEST_CASE("spectral, held: cantilever frequencies beta L = 1.87510, 4.69409, 7.85476 and the tip-mass roots (rel 1e-8 with 16 modes)") {
  const double betaL[3] = {1.87510406871196, 4.69409113297418, 7.85475743823761};
  for (double L : {0.3, 1.8, 2.9}) {
    const Model m = test::model_of(test::held_case(L), with(kSpectral, {"beam.modes=16"}));
    const Eigen::VectorXd w = spectral_frequencies(m);
    for (int k = 0; k < 3; ++k) {
      const double exact = betaL[k] * betaL[k] * std::sqrt(m.beam.EI / (m.beam.mass_per_length * std::pow(L, 4)));
      INFO("L = " << L << " mode " << k + 1);
      CHECK(w[k] == doctest::Approx(exact).epsilon(1e-8));
    }
  }
  // Tip mass: first root of 1 + cos x cosh x + r x (cos x sinh x - sin x cosh x) = 0 by bisection.
  const double L = 1.8, me = 2.0;
  const Model m = test::model_of(test::held_case(L), with(kSpectral, {"beam.modes=16", "beam.end_mass=2"}));
  const double r = me / (m.beam.mass_per_length * L);
  auto f = [r](double x) {
    return 1 + std::cos(x) * std::cosh(x) + r * x * (std::cos(x) * std::sinh(x) - std::sin(x) * std::cosh(x));
  };
  double a = 0.5, b = 1.8750;
  for (int it = 0; it < 200; ++it) {
    const double c = 0.5 * (a + b);
    ((f(c) > 0) == (f(a) > 0) ? a : b) = c;
  }
  const double exact = a * a * std::sqrt(m.beam.EI / (m.beam.mass_per_length * std::pow(L, 4)));
  CHECK(spectral_frequencies(m)[0] == doctest::Approx(exact).epsilon(1e-8));
}

TEST_CASE("spectral, held: a uniform load (gravity across the beam) deflects the tip by q L^4 / (8 EI) (rel 1e-12)") {
  for (double L : {0.5, 1.8}) {
    nlohmann::json j = test::held_case(L);
    j["gravity"] = {0.0, -9.81};
    const Model m = test::model_of(j, with(kSpectral, {"beam.modes=6"}));
    const spectral::BasisIntegrals B = spectral::basis_integrals(6);
    spectral::System s(6);
    spectral::assemble(m, B, arm_kinematics(m, 0.0), s);
    // Static: K a = f. (K holds the axial-force term too; it is zero across gravity.)
    const Eigen::VectorXd a = s.K.partialPivLu().solve(s.f);
    const double q = -m.beam.mass_per_length * 9.81;
    CHECK(spectral::tip_deflection(B, a) == doctest::Approx(q * std::pow(L, 4) / (8 * m.beam.EI)).epsilon(1e-12));
  }
}

TEST_CASE("spectral with 2 modes equals the FE free segment on one element: the same cubic space, no shared code (1e-9 of peak)") {
  // With n = 1 the whole free part is the free segment (core/segment.cpp),
  // a cubic clamped at the exit; two integrated Legendre functions span the
  // same cubics. Deploying while rotating exercises every sliding term of the
  // segment (its V, V' and Coriolis terms); zero initial deflection gives
  // both the same initial velocity. Measured: 6.4e-14 of peak (RMS).
  const std::string path = test::repo_path("cases/fig07_deploy_rotate.json");
  const std::vector<std::string> base = {"formulation=consistent", "initial.tip_deflection=0", "beam.elements=1",
                                         "solver.rtol=1e-10", "solver.atol=1e-14"};
  const test::Trace fe = test::run_trace(load_case(path, base));
  const test::Trace sp = test::run_trace(load_case(path, with(base, {"beam.discretisation=spectral", "beam.modes=2"})));
  REQUIRE(fe.result.ok);
  REQUIRE(sp.result.ok);
  CHECK(rms_of_peak(fe.tip, sp.tip) < 1e-12);
}

namespace {
// Energy balance of constant-speed sliding out of a fixed hub, relative to
// the energy that flowed out: |E(T) - E(0) - int -1/2 EI V w''(exit)^2| / |int|.
double spectral_energy_mismatch(int modes, const std::string& rtol, double* flowed = nullptr) {
  const double V = 0.3, dt = 1e-4;
  const Model m = test::model_of(test::paper_case(), with(kSpectral, {"beam.modes=" + std::to_string(modes),
                                                                      "duration=3", "solver.rtol=" + rtol,
                                                                      "solver.atol=1e-16"}));
  std::vector<double> E, F;
  simulate(m, dt, [&](const Sample& s) {
    E.push_back(s.elastic_energy);
    F.push_back(-0.5 * m.beam.EI * V * s.exit_curvature * s.exit_curvature);
  });
  // Simpson's rule (the samples are dense output of the collocation polynomial).
  double integral = 0;
  for (size_t i = 0; i + 2 < F.size(); i += 2) integral += dt / 3 * (F[i] + 4 * F[i + 1] + F[i + 2]);
  if (flowed) *flowed = integral;
  return std::abs((E.back() - E.front()) - integral) / std::abs(integral);
}
}  // namespace

TEST_CASE("spectral: dE/dt = -1/2 EI V w''(exit)^2 for constant-speed deployment, mismatch falling with the modes") {
  // Galerkin does not satisfy the identity exactly: the material velocity
  // Dw/Dt = phi a' + (1 - eta) V/L phi' a is not in the clamped test space.
  // Measured (rtol 1e-10): 1.0e-3 (8 modes), 2.1e-4 (16), 1.3e-5 (24); at 24
  // modes it moves with rtol (1.3e-5 .. 3.6e-5 from 1e-10 to 1e-8): the
  // damping of the basis' stiff top modes by the L-stable integrator.
  double prev = 1.0;
  for (int P : {8, 16, 24}) {
    double flowed = 0;
    const double mis = spectral_energy_mismatch(P, "1e-10", &flowed);
    INFO("P = " << P << " flowed " << flowed << " J, mismatch " << mis);
    CHECK(flowed < 0.0);
    CHECK(mis < prev);
    prev = mis;
  }
  CHECK(prev < 5e-5);
}

TEST_CASE("the consistent FE model converges to the spectral reference as n grows, with either transition element (fig04, fig07)") {
  // The independent check issue 12 asked for. Before the fix in
  // core/assemble.cpp (the paper's gyroscopic term was added to every element
  // whenever a free segment was present) the free segment stalled at 5.6e-3
  // (fig04) of peak for every n. Measured now, RMS of peak against 32 modes:
  //   fig04 free_segment 6.8e-4 / 1.5e-4 / 2.8e-5 (n = 16 / 32 / 64), full_length 6.5e-4 / 1.4e-4 / 2.8e-5.
  // The reference's own error (32 against 40 modes) is 2.0e-6.
  for (const std::string name : {"fig04_deploy", "fig07_deploy_rotate"}) {
    const std::string path = test::repo_path("cases/" + name + ".json");
    const test::Trace ref = test::run_trace(
        load_case(path, with(kSpectral, {"beam.modes=32", "solver.rtol=1e-8", "solver.atol=1e-16"})));
    REQUIRE(ref.result.ok);
    for (const std::string element : {"free_segment", "full_length"}) {
      double prev = 1.0;
      for (int n : {16, 32, 64}) {
        const test::Trace fe = test::run_trace(load_case(
            path, {"formulation=consistent", "beam.transition_element=" + element,
                   "beam.elements=" + std::to_string(n), "solver.rtol=1e-8"}));
        REQUIRE(fe.result.ok);
        const double e = rms_of_peak(fe.tip, ref.tip);
        INFO(name << " " << element << " n = " << n << ": RMS " << e << " of peak");
        CHECK(e < 0.5 * prev);
        if (n == 32) CHECK(e < 5e-4);
        if (n == 64) CHECK(e < 1e-4);
        prev = e;
      }
    }
  }
}

TEST_CASE("estimate bounds the true error (against the spectral reference) on every paper case, consistent, n = 4") {
  // `slidelink estimate` sees only the mesh against itself (2n, 4n) and the
  // run against a tighter one; the reference says what the error really is.
  for (const auto& entry : std::filesystem::directory_iterator(test::repo_path("cases"))) {
    if (entry.path().extension() != ".json") continue;
    const std::string path = entry.path().string();
    const Model m = load_case(path, {"formulation=consistent"});
    const ErrorEstimate est = estimate_errors(m);
    REQUIRE(est.ok);
    const TipTrace run = tip_trace(m, m.output_interval);
    const TipTrace ref = tip_trace(
        load_case(path, with(kSpectral, {"beam.modes=24", "solver.rtol=1e-8", "solver.atol=1e-16"})),
        m.output_interval);
    REQUIRE(ref.result.ok);
    const ErrorMetrics truth = error_metrics(run.tip, ref.tip);
    const double bound = est.space_max + est.time_max;
    INFO(m.name << ": estimated " << bound << " m, true " << truth.max_abs << " m (ratio " << bound / truth.max_abs
                << ")");
    CHECK(bound >= truth.max_abs);
    CHECK(bound <= 5.0 * truth.max_abs);
  }
}

TEST_CASE("every paper case, consistent: the free segment against the spectral reference at n = 8 and 32 (below 5e-4 of peak at 32, order above 2)") {
  // bench/reference_study.sh has the whole table (docs/spectral.md). Measured
  // RMS of peak at n = 8 / 32: fig04 3.7e-3 / 1.4e-4 (order 2.4), fig10 2.1e-5 /
  // 1.6e-7 (3.5), fig14 1.1e-4 / 4.0e-7 (4.1); lowest order 2.4 (fig04, fig07).
  // Measured here (RMS of peak at n = 32), bounds ~4x: fig04 1.5e-4, fig05
  // 7.2e-5, fig06 4.1e-6, fig07 1.2e-4, fig08 3.5e-5, fig10 1.3e-7, fig10 end
  // mass 3.9e-8, fig11 1.2e-7, fig11 end mass 5.0e-8, fig13 1.3e-7, fig13 end
  // mass 2.9e-8, fig14 4.3e-7, fig14 end mass 9.8e-8; lowest order 2.31 (fig07).
  const std::map<std::string, double> tol = {
      {"fig04_deploy", 5e-4},           {"fig05_retract", 3e-4},
      {"fig06_deploy_endmass", 1.5e-5}, {"fig07_deploy_rotate", 5e-4},
      {"fig08_retract_rotate", 1.5e-4}, {"fig10_config1_forward", 5e-7},
      {"fig10_config1_forward_endmass", 1.5e-7}, {"fig11_config1_reverse", 5e-7},
      {"fig11_config1_reverse_endmass", 2e-7}, {"fig13_config2_forward", 5e-7},
      {"fig13_config2_forward_endmass", 1.2e-7}, {"fig14_config2_reverse", 1.5e-6},
      {"fig14_config2_reverse_endmass", 4e-7}};
  for (const auto& entry : std::filesystem::directory_iterator(test::repo_path("cases"))) {
    if (entry.path().extension() != ".json") continue;
    const std::string path = entry.path().string();
    const TipTrace ref =
        tip_trace(load_case(path, with(kSpectral, {"beam.modes=24", "solver.rtol=1e-8", "solver.atol=1e-16"})), 0.005);
    REQUIRE(ref.result.ok);
    double e[2];
    for (int k = 0; k < 2; ++k) {
      const Model m = load_case(path, {"formulation=consistent", "beam.elements=" + std::to_string(k ? 32 : 8),
                                       "solver.rtol=1e-8", "output.interval=0.005"});
      const TipTrace fe = tip_trace(m, 0.005);
      REQUIRE(fe.result.ok);
      const ErrorMetrics d = error_metrics(fe.tip, ref.tip);
      e[k] = d.rms / d.peak_ref;
    }
    const double order = observed_order(e[0], e[1], 4.0);
    INFO(entry.path().stem().string() << ": RMS " << e[0] << " / " << e[1] << " of peak, order " << order);
    REQUIRE(tol.count(entry.path().stem().string()) == 1);  // a new case needs its measured bound here
    CHECK(e[1] < tol.at(entry.path().stem().string()));
    CHECK(order > 2.0);
  }
}
