// Fixed free length, fixed hub: cantilever frequencies and static deflections
// against Euler-Bernoulli beam theory (docs/model.md section 8).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>

#include "core/assemble.hpp"
#include "core/modal.hpp"
#include "core/statics.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace {

constexpr double kBetaL[3] = {1.87510407, 4.69409113, 7.85475744};

Model fixed(double L, int n, double me = 0.0) {
 return test::model_of(test::held_case(L),
                        {"beam.elements=" + std::to_string(n), "beam.end_mass=" + std::to_string(me)});
}

// Roots of 1 + cos x cosh x + r x (cos x sinh x - sin x cosh x) = 0 (r = m_e / (rho L)).
double tip_mass_root(int k, double r) {
  auto f = [r](double x) {
    return 1 + std::cos(x) * std::cosh(x) + r * x * (std::cos(x) * std::sinh(x) - std::sin(x) * std::cosh(x));
  };
  // With a tip mass the k-th root lies below the k-th clamped-free root, above the (k-1)-th clamped-pinned one.
  const double lo_start[3] = {0.3, 3.0, 6.5};
  double a = lo_start[k], b = kBetaL[k] + 1e-9, fa = f(a);
  // Scale the bracket so that f changes sign.
  for (double x = a; x < b; x += 0.01)
    if ((f(x) > 0) != (fa > 0)) { b = x; a = x - 0.01; fa = f(a); break; }
  for (int it = 0; it < 200; ++it) {
    const double c = 0.5 * (a + b);
    if ((f(c) > 0) == (fa > 0)) a = c, fa = f(c); else b = c;
  }
  return 0.5 * (a + b);
}

double omega(double bl, const Model& m, double L) {
  return bl * bl * std::sqrt(m.beam.EI / (m.beam.mass_per_length * std::pow(L, 4)));
}

}  // namespace

TEST_CASE("cantilever frequencies converge to beta L = 1.87510, 4.69409, 7.85476") {
  // L = 1.8 puts the exit on a node; L = 2.0 inside an element (transition element active).
  for (double L : {1.8, 2.0}) {
    double prev[3] = {1e9, 1e9, 1e9};
    for (int n : {4, 8, 16, 32, 64}) {
      const Model m = fixed(L, n);
      const Eigen::VectorXd w = natural_frequencies(m, L, 3);
      REQUIRE(w.size() == 3);
      for (int k = 0; k < 3; ++k) {
        const double err = std::abs(w[k] / omega(kBetaL[k], m, L) - 1.0);
        INFO("L = " << L << ", n = " << n << ", mode " << k + 1 << ", rel err " << err);
        CHECK(err <= prev[k] * 1.0000001);  // monotone in n
        prev[k] = err;
      }
    }
    // Finest mesh (n = 64): relative error bound per mode. Measured
    // L = 1.8: 6.6e-9, 3.2e-7, 2.5e-6; L = 2.0: 3.7e-9, 2.1e-7, 1.6e-6.
    CHECK(prev[0] < 1e-8);
    CHECK(prev[1] < 5e-7);
    CHECK(prev[2] < 5e-6);
  }
}

TEST_CASE("exit on a node: n = 4 (two free elements) within 0.06% / 1% / 25% of the first three modes") {
  // Measured 4.8e-4, 8.5e-3, 0.22.
  const Model m = fixed(1.8, 4);
  const Eigen::VectorXd w = natural_frequencies(m, 1.8, 3);
  CHECK(std::abs(w[0] / omega(kBetaL[0], m, 1.8) - 1) < 6e-4);
  CHECK(std::abs(w[1] / omega(kBetaL[1], m, 1.8) - 1) < 1e-2);
  CHECK(std::abs(w[2] / omega(kBetaL[2], m, 1.8) - 1) < 0.25);
}

TEST_CASE("cantilever with a tip mass: frequency equation roots (rel 5e-9 / 5e-7 / 5e-6 at n = 64)") {
  // Measured modes 1, 2, 3: L = 1.8 1.5e-9, 1.7e-7, 1.7e-6; L = 2.0 6.5e-10, 1.1e-7, 1.1e-6.
  const double tol[3] = {5e-9, 5e-7, 5e-6};
  for (double L : {1.8, 2.0}) {
    const double me = 2.0, r = me / (4.015 * L);
    const Model m = fixed(L, 64, me);
    const Eigen::VectorXd w = natural_frequencies(m, L, 3);
    for (int k = 0; k < 3; ++k) {
      const double ref = omega(tip_mass_root(k, r), m, L);
      INFO("L = " << L << " mode " << k + 1 << ": " << w[k] << " vs " << ref);
      CHECK(std::abs(w[k] / ref - 1) < tol[k]);
    }
    // The end mass lowers every frequency.
    const Eigen::VectorXd w0 = natural_frequencies(fixed(L, 64), L, 3);
    for (int k = 0; k < 3; ++k) CHECK(w[k] < w0[k]);
  }
}

TEST_CASE("static tip load gives P L^3 / (3 EI), also with the exit inside an element (rel 1e-11)") {
  for (double L : {1.8, 2.0, 2.95, 0.5}) {
    for (int n : {4, 7, 16}) {
      const Model m = fixed(L, n);
      const MeshStatus s = mesh_status(m, L);
      const double P = 3.0;
      const Eigen::VectorXd q = static_tip_load(m, s, P);
      const double exact = P * L * L * L / (3 * m.beam.EI);
      const double e_w = std::abs(q[m.dofs - 2] / exact - 1), e_slope = std::abs(q[m.dofs - 1] / (P * L * L / (2 * m.beam.EI)) - 1);
      INFO("L = " << L << " n = " << n << ": tip deflection rel err " << e_w << ", slope " << e_slope);
      CHECK(e_w < 1e-11);  // measured up to 1.1e-12 (round-off of the short transition element)
      CHECK(e_slope < 1e-11);
    }
  }
}

TEST_CASE("uniform load (gravity across the beam) gives q L^4 / (8 EI) with the exit on a node (rel 5e-13)") {
  const double L = 1.8;
  nlohmann::json j = test::held_case(1.8);
  j["gravity"] = {0.0, -9.81};
  const Model m = test::model_of(j, {"formulation=consistent", "beam.elements=8"});
  const MeshStatus s = mesh_status(m, L);
  System sys(m);
  const Kinematics k = arm_kinematics(m, 0.0);
  assemble_dkf(m, k, s, sys);  // theta = 0: gravity purely transverse, no axial force
  const int N = s.active_dofs;
  Eigen::VectorXd x = sys.f.head(N);
  REQUIRE(sys.K.factor());
  BandMatrix K = sys.K;
  K.solve(x.data());
  const double q = -9.81 * m.beam.mass_per_length;
  const double e_w = std::abs(x[N - 2] / (q * std::pow(L, 4) / (8 * m.beam.EI)) - 1);
  CHECK(e_w < 5e-13);  // measured 4.0e-14
}

TEST_CASE("rotation at constant rate: centrifugal stiffening beats spin softening") {
  // A beam spinning about the hub: first in-plane frequency rises with theta_dot
  // (Southwell: w^2 ~ w0^2 + k Omega^2 with k > 0 for the first mode of a hub-clamped beam).
  const Model m = test::model_of(test::held_case(1.8), {"formulation=consistent", "beam.elements=16",
                                                "joints.theta2.profile=constant_rate",
                                                "joints.theta2.start=0", "joints.theta2.rate=3"});
  const Kinematics k = arm_kinematics(m, 0.0);
  const double w0 = natural_frequencies(m, 1.8, 1)[0];
  const double w = natural_frequencies(m, 1.8, 1, &k)[0];
  const double southwell = (w * w - w0 * w0) / 9.0;  // k in w^2 = w0^2 + k Omega^2, Omega = 3 rad/s
  INFO("w0 = " << w0 << " rad/s, w = " << w << " rad/s, Southwell coefficient " << southwell);
  CHECK(w > w0);
  CHECK(southwell > 0.15);  // measured 0.367
  CHECK(southwell < 1.0);
}

TEST_CASE("short free length: the free-segment transition element keeps n = 4 at +0.475% of the first cantilever frequency, its one-element error") {
  // Less than one element outside the hub: the paper's transition element
  // (full-length mass) is 8.5-85% low; the free segment is a Hermite
  // cantilever of the free length (one-element error +0.48%).
  for (double L : {0.1, 0.2, 0.3, 0.45, 0.6, 0.9}) {
    const Model seg = test::model_of(test::held_case(L), {"formulation=consistent"});
    const Model full = test::model_of(test::held_case(L), {"formulation=consistent", "beam.transition_element=full_length"});
    REQUIRE(seg.segment);
    const double exact = omega(kBetaL[0], seg, L);
    const double e_seg = natural_frequencies(seg, L, 1)[0] / exact - 1;
    const double e_full = natural_frequencies(full, L, 1)[0] / exact - 1;
    INFO("L/l = " << L / 0.9 << ": free segment " << e_seg << ", full length " << e_full);
    CHECK(e_seg == doctest::Approx(4.754e-3).epsilon(1e-3));  // measured 4.7543e-3 at every L: one Hermite element
    if (L < 0.9) CHECK(e_full < -0.08);
  }
}

TEST_CASE("the static tip-load shape's modal content: cantilever mode k carries 12 / (beta_k L)^4 of the tip deflection, the mesh's top mode's part falls as n^-3") {
  // From phi_k(L)^2 = 4 / (rho L) for M-orthonormal cantilever modes:
  // a_k phi_k(L) = phi_k(L)^2 P / omega_k^2 = 12 / (beta_k L)^4 of P L^3 / (3 EI).
  const ModalContent c = initial_modal_content(fixed(1.8, 32));
  REQUIRE(c.tip.size() == 32);  // 16 free elements, the exit node clamped
  const double tip0 = c.tip.sum();
  CHECK(tip0 == doctest::Approx(-0.005).epsilon(1e-12));  // the parts sum to the initial tip deflection
  for (int k = 0; k < 3; ++k) {
    const double exact = 12.0 / std::pow(kBetaL[k], 4);
    INFO("mode " << k + 1 << ": " << c.tip[k] / tip0 << " of the tip, exact " << exact);
    const double tol[3] = {1e-6, 5e-5, 3e-4};  // measured 2.6e-7, 1.0e-5, 7.9e-5
    CHECK(c.tip[k] / tip0 == doctest::Approx(exact).epsilon(tol[k]));
  }
  double prev = 0.0;
  for (int n : {8, 16, 32, 64}) {
    const ModalContent cn = initial_modal_content(fixed(1.8, n));
    const double top = std::abs(cn.tip[cn.tip.size() - 1] / cn.tip.sum());
    INFO("n = " << n << ": top mode " << cn.omega[cn.omega.size() - 1] << " rad/s, " << top << " of the tip");
    if (prev > 0.0) CHECK(prev / top == doctest::Approx(8.0).epsilon(0.1));  // measured 8.4, 8.0, 8.0
    prev = top;
  }
  // The fastest mode above 1e-5 of the tip: a physical mode once the mesh
  // resolves it, the same at n = 64 and 128 (within 0.1%); at n = 4 the
  // mesh's top mode, far below it.
  const double w64 = initial_modal_content(fixed(1.8, 64)).fastest_above(1e-5);
  const double w128 = initial_modal_content(fixed(1.8, 128)).fastest_above(1e-5);
  const ModalContent c4 = initial_modal_content(fixed(1.8, 4));
  CHECK(w128 == doctest::Approx(w64).epsilon(1e-3));
  CHECK(c4.fastest_above(1e-5) == c4.omega[c4.omega.size() - 1]);
  CHECK(c4.fastest_above(1e-5) < 0.25 * w64);
}
