// Independent references for the elastic assembly (core/assemble.cpp,
// core/segment.cpp) and the buckling estimate (exit_axial_load): every
// reference here is a second algorithm that shares none of the product's
// code. The file has its own Gauss-Legendre rule (Newton on P_n), its own
// Hermite functions (inverse of the cubic interpolation matrix), its own
// joint profiles read from the case JSON, and takes every velocity and
// acceleration by finite differences in time of positions; only the case
// JSON and the mesh status's DOF layout (checked against its own) are shared.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/assemble.hpp"
#include "tests/support.hpp"

using namespace slidelink;
using nlohmann::json;

namespace {

using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;
using V2 = Eigen::Vector2d;
const double kPi = std::acos(-1.0);

// A number for a --set value, to full precision.
std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// ---------------------------------------------------------------- numerics

// Gauss-Legendre rule on [0, 1]: roots of P_n by Newton from Chebyshev guesses.
struct Rule {
  std::vector<double> x, w;
};
Rule gauss(int n) {
  auto legendre = [n](double z, double& dp) {
    double p0 = 1.0, p1 = z;
    for (int k = 2; k <= n; ++k) {
      const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = n * (z * p1 - p0) / (z * z - 1.0);
    return p1;
  };
  Rule r;
  for (int i = 1; i <= n; ++i) {
    double z = std::cos(kPi * (i - 0.25) / (n + 0.5)), dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      const double dz = legendre(z, dp) / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    legendre(z, dp);
    r.x.push_back(0.5 * (1.0 - z));
    r.w.push_back(1.0 / ((1.0 - z * z) * dp * dp));  // 2 / ((1 - z^2) P_n'^2), halved for [0, 1]
  }
  return r;
}
const Rule& rule() {
  static const Rule r = gauss(8);  // exact to degree 15: every integrand here is a polynomial of lower degree
  return r;
}
// int_a^b f(x) dx, f returning anything with + and scalar *.
template <class F>
auto integrate(double a, double b, F f, const Rule& r = rule()) {
  decltype(f(a)) sum = (r.w[0] * (b - a)) * f(a + (b - a) * r.x[0]);
  for (size_t g = 1; g < r.x.size(); ++g) sum += (r.w[g] * (b - a)) * f(a + (b - a) * r.x[g]);
  return sum;
}

// d/dt of f at t: five-point central difference.
template <class F>
auto ddt(F f, double t, double h) -> decltype(f(t)) {
  return ((f(t - 2 * h) - f(t + 2 * h)) + 8.0 * (f(t + h) - f(t - h))) / (12.0 * h);
}
constexpr double kH = 2e-3;  // time step of the differences [s]

// Cubic Hermite functions on [0, l] for DOFs [w0, w0', w1, w1']: the columns
// of the inverse of the matrix taking monomial coefficients to those DOFs.
struct Hermite {
  Eigen::Matrix4d C;  // column k: monomial coefficients of shape function k
  explicit Hermite(double l) {
    Eigen::Matrix4d A;
    A << 1, 0, 0, 0, 0, 1, 0, 0, 1, l, l * l, l * l * l, 0, 1, 2 * l, 3 * l * l;
    C = A.inverse();
  }
  // d-th derivative of the four shape functions at x.
  Eigen::Vector4d at(double x, int d = 0) const {
    Eigen::Vector4d mono = Eigen::Vector4d::Zero();
    for (int j = d; j < 4; ++j) {
      double c = 1.0;
      for (int k = 0; k < d; ++k) c *= j - k;
      mono[j] = c * std::pow(x, j - d);
    }
    return C.transpose() * mono;
  }
};

Mat dense(const BandMatrix& B) {
  const int N = B.size();
  Mat A = Mat::Zero(N, N);
  for (int i = 0; i < N; ++i)
    for (int j = std::max(0, i - 3); j < std::min(N, i + 4); ++j) A(i, j) = B(i, j);
  return A;
}

// max |a - b| / max(max |b|, floor).
double rel_err(const Mat& a, const Mat& b, double floor) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), floor);
}

// ------------------------------------------------------ the arm, from JSON

// A joint profile read from its JSON (docs/case-format.md), positions only.
struct Joint {
  int kind = 0;  // 0 hold, 1 constant_rate, 2 cycloidal
  double a = 0, rate = 0, delta = 0, T = 1, t0 = 0;
  Joint() = default;
  explicit Joint(const json& p) : a(p.at("start")) {
    const std::string k = p.at("profile");
    if (k == "constant_rate") kind = 1, rate = p.at("rate");
    if (k == "cycloidal") kind = 2, delta = p.at("delta"), T = p.at("time"), t0 = p.value("begin", 0.0);
    if (k != "hold" && kind == 0) throw std::invalid_argument("profile " + k);
  }
  double operator()(double t) const {
    if (kind == 1) return a + rate * t;
    const double tau = std::clamp((t - t0) / T, 0.0, 1.0);
    return a + delta * (tau - std::sin(2 * kPi * tau) / (2 * kPi));  // delta = 0 for hold
  }
};

// The beam on the arm, read from the case JSON alone.
struct Arm {
  Joint theta1, theta2, slide;
  double Lt, rho, EI, me, Lh, ls;
  V2 g;
  int n;
  bool paper, segment;
  explicit Arm(const json& j)
      : Lt(j["beam"]["length"]), rho(j["beam"]["mass_per_length"]),
        EI(j["beam"]["EI"]), me(j["beam"].value("end_mass", 0.0)), Lh(j["hub"]["length"]),
        ls(j["arm"].value("shoulder_length", 0.0)), n(j["beam"]["elements"]) {
    const json& jj = j.at("joints");
    if (jj.contains("theta1")) theta1 = Joint(jj["theta1"]);
    if (jj.contains("theta2")) theta2 = Joint(jj["theta2"]);
    slide = Joint(jj.at("slide"));
    const json gj = j.value("gravity", json::array({0.0, 0.0}));
    g = {gj[0].get<double>(), gj[1].get<double>()};
    paper = j.value("formulation", "consistent") == "paper";
    segment = !paper && j["beam"].value("transition_element", "free_segment") == "free_segment";
    if (paper) g.setZero();  // the paper's assumption 3: no gravity on the elastic coordinates
  }
  double l() const { return Lt / n; }
  double theta(double t) const { return theta1(t) + theta2(t); }
  V2 e1(double t) const { return {std::cos(theta(t)), std::sin(theta(t))}; }
  V2 e2(double t) const { return {-std::sin(theta(t)), std::cos(theta(t))}; }
  V2 o(double t) const { return ls * V2(std::cos(theta1(t)), std::sin(theta1(t))); }
  double S(double t) const { return Lh + slide(t) - Lt; }  // tail position x1 [m]
  // Rigid position of the material point s (distance from the tail) [m].
  V2 rigid(double s, double t) const { return o(t) + (S(t) + s) * e1(t); }
  // Its axial acceleration, e1 . r'' (the second difference of positions).
  double axial_acc(double s, double t) const {
    auto v = [&](double tau) { return ddt([&](double x) { return rigid(s, x); }, tau, kH); };
    return e1(t).dot(ddt(v, t, kH));
  }
};

// ---------------------------------- check 1-2: Lagrange's equations by FD

// One piece of the free beam at the centre instant: a free element, the
// transition element as the free segment, or as the paper's full-length element.
struct Piece {
  enum Kind { free, segment, full_length } kind;
  int element;  // 0-based
};

struct Reference {
  const Arm& arm;
  int first;  // first free node
  int N;      // active DOFs
  std::vector<Piece> pieces;
  Hermite element{1.0};  // on the element length

  // Mass domain of a piece at time t, in material s [m].
  std::pair<double, double> domain(const Piece& p, double t) const {
    const double l = arm.l(), s1 = (p.element + 1) * l;
    if (p.kind == Piece::segment) return {arm.Lh - arm.S(t), s1};
    return {p.element * l, s1};
  }
  // d-th s-derivative of the N shape values at material s, time t.
  Vec phi(const Piece& p, double s, double t, int d = 0) const {
    Vec v = Vec::Zero(N);
    const double l = arm.l();
    if (p.kind == Piece::segment) {
      const double eps = arm.S(t) + (p.element + 1) * l - arm.Lh, xi = arm.S(t) + s - arm.Lh;
      const Eigen::Vector4d h = Hermite(eps).at(xi, d);
      v[0] = h[2], v[1] = h[3];
      return v;
    }
    const Eigen::Vector4d h = element.at(s - p.element * l, d);
    for (int a = 0; a < 4; ++a) {
      const int r = 2 * (p.element - first) + a;
      if (r >= 0) v[r] = h[a];
    }
    return v;
  }
  // Tension at material s: axial inertia and weight of everything beyond it [N].
  double tension(double s, double t) const {
    const double gp = arm.g.dot(arm.e1(t));
    double T = arm.rho * integrate(s, arm.Lt, [&](double x) { return gp - arm.axial_acc(x, t); });
    if (!arm.paper) T += arm.me * (gp - arm.axial_acc(arm.Lt, t));
    return T;
  }

  // The kinetic energy's coefficients at t: the velocity of a point is
  // A qd + B q + v0 (A, B: 2 x N); T = 1/2 qd'M qd + qd'P q + 1/2 q'Q q + b'qd + c'q + ...
  struct Kinetic {
    Mat M, P, Q;
    Vec b, c;
  };
  void add_point(Kinetic& k, double mass, const Piece& p, double s, double t) const {
    auto Ae = [&](double tau) -> Mat { return arm.e2(tau) * phi(p, s, tau).transpose(); };
    const Mat A = Ae(t);
    Mat B = ddt(Ae, t, kH);
    if (arm.paper) {  // eq. 7's convective S' u', a field over the hub frame
      const double Sd = ddt([&](double x) { return arm.S(x); }, t, kH);
      B += Sd * arm.e2(t) * phi(p, s, t, 1).transpose();
    }
    const V2 v0 = ddt([&](double tau) { return arm.rigid(s, tau); }, t, kH);
    k.M += mass * A.transpose() * A;
    k.P += mass * A.transpose() * B;
    k.Q += mass * B.transpose() * B;
    k.b += mass * A.transpose() * v0;
    k.c += mass * B.transpose() * v0;
  }
  // Pieces fixed at the centre instant, domains at t (an open segment's mass flows in).
  Kinetic kinetic(double t) const {
    Kinetic k{Mat::Zero(N, N), Mat::Zero(N, N), Mat::Zero(N, N), Vec::Zero(N), Vec::Zero(N)};
    const Rule& r = rule();
    for (const Piece& p : pieces) {
      const auto [a, b] = domain(p, t);
      for (size_t g = 0; g < r.x.size(); ++g) add_point(k, arm.rho * r.w[g] * (b - a), p, a + (b - a) * r.x[g], t);
    }
    if (arm.me > 0.0) add_point(k, arm.me, pieces.back(), arm.Lt, t);
    return k;
  }

  // M qdd + D qd + K q = f from d/dt dT/dqd - dT/dq + dV/dq = 0.
  struct Equations {
    Mat M, D, K, Kb;  // Kb: the bending part of K
    Vec f;
  };
  Equations equations(double t) const {
    const Kinetic k = kinetic(t);
    const Mat Md = ddt([&](double x) { return kinetic(x).M; }, t, kH);
    const Mat Pd = ddt([&](double x) { return kinetic(x).P; }, t, kH);
    const Vec bd = ddt([&](double x) { return kinetic(x).b; }, t, kH);
    Mat K = Pd - k.Q, Kb = Mat::Zero(N, N);
    Vec f = k.c - bd;
    // V = 1/2 int EI u''^2 + 1/2 int T u'^2 - int rho g.r - m_e g.r_tip.
    const double gperp = arm.g.dot(arm.e2(t));
    for (const Piece& p : pieces) {
      const auto [a, b] = domain(p, t);
      K += integrate(a, b, [&](double s) -> Mat {
        const Vec d1 = phi(p, s, t, 1);
        return tension(s, t) * d1 * d1.transpose();
      });
      f += integrate(a, b, [&](double s) -> Vec { return arm.rho * gperp * phi(p, s, t); });
      // Bending over the free part only: the transition element's is a cantilever of its free length.
      const double lo = std::max(a, arm.Lh - arm.S(t));
      Piece bent = p;
      if (p.kind == Piece::full_length) bent.kind = Piece::segment;
      Kb += integrate(lo, b, [&](double s) -> Mat {
        const Vec d2 = phi(bent, s, t, 2);
        return arm.EI * d2 * d2.transpose();
      });
    }
    if (arm.me > 0.0) {
      f[N - 2] += arm.me * gperp;
      // The paper's end-mass axial force: 1/2 T_e (S_e - L_h) q'_e^2 (eq. 63).
      if (arm.paper) K(N - 1, N - 1) += -arm.me * arm.axial_acc(arm.Lt, t) * (arm.S(t) + arm.Lt - arm.Lh);
    }
    return {k.M, Md + k.P - k.P.transpose(), K + Kb, Kb, f};
  }
};

Reference reference_at(const Arm& arm, double t, double release) {
  const double l = arm.l();
  Reference r{arm, 0, 0, {}, Hermite(l)};
  while (r.first <= arm.n && arm.S(t) + r.first * l - arm.Lh <= release) ++r.first;
  r.N = 2 * (arm.n + 1 - r.first);
  if (r.first >= 1 && r.first <= arm.n)
    r.pieces.push_back({arm.segment ? Piece::segment : Piece::full_length, r.first - 1});
  for (int i = r.first; i < arm.n; ++i) r.pieces.push_back({Piece::free, i});
  return r;
}

// Compares the product's M, D, K, f with the FD Lagrangian at t; returns the worst relative error.
double compare_at(const json& j, double t, std::string* detail) {
  const Model m = test::model_of(j);
  const Arm arm(j);
  const Reference ref = reference_at(arm, t, m.solver.release_length);
  const Kinematics k = arm_kinematics(m, t);
  const MeshStatus s = mesh_status(m, k.L.q, k.L.qd);
  REQUIRE(s.first_active == ref.first);
  REQUIRE(s.active_dofs == ref.N);
  System sys(m);
  BandMatrix Kb(m.dofs);
  assemble_mass(m, s, sys.M);
  assemble_dkf(m, k, s, sys);
  assemble_bending(m, s, Kb);
  const Reference::Equations e = ref.equations(t);
  // Bending (up to EI / eps^3) and the motion's part of K (K - K_b) apart,
  // so the second is not measured against the first. Scales of quantities
  // that may vanish: D against |M| / s, K - K_b against |M| / s^2, f against |M| m/s^2.
  const double m_scale = e.M.cwiseAbs().maxCoeff();
  const double eM = rel_err(dense(sys.M), e.M, 0.0);
  const double eD = rel_err(dense(sys.D), e.D, m_scale);
  const double eK = std::max(rel_err(dense(Kb), e.Kb, 0.0), rel_err(dense(sys.K) - dense(Kb), e.K - e.Kb, m_scale));
  const double ef = (sys.f.head(ref.N) - e.f).cwiseAbs().maxCoeff() / std::max(e.f.cwiseAbs().maxCoeff(), m_scale);
  *detail = "t = " + num(t) + ", transition " + num(s.transition) + " eps " +
            num(s.transition_free) + ": M " + num(eM) + ", D " + num(eD) +
            ", K " + num(eK) + ", f " + num(ef) + " (|D| " +
            num(e.D.cwiseAbs().maxCoeff()) + ", |f| " + num(e.f.cwiseAbs().maxCoeff()) + ")";
  return std::max({eM, eD, eK, ef});
}

json fig07_loaded() {
  json j = test::paper_case();
  j["joints"]["theta2"] = {{"profile", "constant_rate"}, {"start", 0.3}, {"rate", 0.4}};
  j["beam"]["end_mass"] = 2.0;
  j["gravity"] = {0.0, -9.81};
  return j;
}

json fig13_loaded() {
  json j = test::paper_case();
  j["joints"]["theta1"] = {{"profile", "cycloidal"}, {"start", 0.0}, {"delta", kPi / 2}, {"time", 4.0}};
  j["joints"]["theta2"] = {{"profile", "cycloidal"}, {"start", 0.0}, {"delta", kPi / 2}, {"time", 4.0}};
  j["joints"]["slide"] = {{"profile", "cycloidal"}, {"start", 1.8}, {"delta", 1.0}, {"time", 4.0}};
  j["beam"]["end_mass"] = 2.0;
  j["gravity"] = {0.0, -9.81};
  return j;
}

// Worst relative error over n = 4, 7 and four instants (transition element
// present at every one, eps from 0.012 to 0.77 m).
double worst_lagrangian(const std::string& label, json j, const std::vector<std::string>& sets) {
  apply_overrides(j, sets);
  double worst = 0.0;
  for (int n : {4, 7}) {
    j["beam"]["elements"] = n;
    for (double t : {0.5, 1.7, 2.55, 3.3}) {
      std::string detail;
      const double err = compare_at(j, t, &detail);
      INFO(label << " n = " << n << " " << detail);
      CHECK(err < 2e-6);  // any real term missing or wrong is far above this
      worst = std::max(worst, err);
    }
  }
  return worst;
}

}  // namespace

// Independent method for the three cases below: Lagrange's equations of the
// kinetic energy of the free beam and end mass (point velocities by
// five-point differences in time of point positions on the moving hub frame,
// h = 2 ms) and of V = bending + gravity + 1/2 int T u'^2, with the tension T
// integrated from the axial inertia and weight of everything beyond each
// point (accelerations by differences of positions); own quadrature and
// Hermite functions; own joint profiles. Two cases, both with gravity
// [0, -9.81] and a 2 kg end mass: fig07-like (theta2 at 0.4 rad/s from 0.3
// rad, sliding at 0.3 m/s) and fig13-like (theta1, theta2, L cycloidal: the
// hub-frame origin accelerates, L'' != 0). Compared: all of M, D, K, f on the
// active DOFs (transition element's rows included), K as bending and the
// rest apart. Error: max |diff| over max |reference| (D, K - K_b and f: over
// max(|ref|, max |M| in units of 1/s, 1/s^2, m/s^2)).

TEST_CASE("lagrangian: consistent formulation, free segment: M, D, K, f equal a finite-difference Lagrangian") {
  // The free segment's shape functions move with eps(t): its material rate
  // N qd + V P q and the inflow of mass (Me') come from the differences too.
  // Measured worst: 1.4e-8 (fig13, n = 7, t = 1.7, eps = 0.096, f); fig07 1.3e-9 (f).
  CHECK(worst_lagrangian("fig07", fig07_loaded(), {"formulation=consistent"}) < 1e-8);
  CHECK(worst_lagrangian("fig13", fig13_loaded(), {"formulation=consistent"}) < 1.5e-7);
}

TEST_CASE("lagrangian: consistent formulation, full-length transition element: M, D, K, f equal a finite-difference Lagrangian") {
  // The reference applies the paper's rule: the transition element keeps its
  // full length l for mass, tension and load, its bending is a cantilever of
  // its free length. Measured worst: 9.9e-12 (fig07), 5.6e-10 (fig13: K - K_b
  // at eps = 0.012, the round-off of subtracting a bending part of EI / eps^3).
  CHECK(worst_lagrangian("fig07", fig07_loaded(), {"formulation=consistent", "beam.transition_element=full_length"}) < 1e-10);
  CHECK(worst_lagrangian("fig13", fig13_loaded(), {"formulation=consistent", "beam.transition_element=full_length"}) < 5e-9);
}

TEST_CASE("lagrangian: paper formulation (eq. 7's S' u', eq. 63's end mass): M, D, K, f equal a finite-difference Lagrangian") {
  // The reference adds eq. 7's convective velocity S' u' to every point (the
  // end mass's too: S' q'_e), drops gravity (assumption 3) and gives the end
  // mass's axial force as eq. 63's 1/2 m_e a (S_e - L_h) q'_e^2 instead of
  // through the tension. Measured worst: 2.8e-10 (fig07), 2.2e-7 (fig13: K - K_b
  // at eps = 0.012, round-off as above; 1.1e-10 at every other instant).
  CHECK(worst_lagrangian("fig07", fig07_loaded(), {}) < 3e-9);
  CHECK(worst_lagrangian("fig13", fig13_loaded(), {}) < 1e-6);
}

// ------------------------------------------------------ check 3: gravity

namespace {

// Product's K and f at t, dense, on the mesh status of that instant.
struct Assembled {
  Mat M, K, Kb;
  Vec f;
};
Assembled assembled(const Model& m, double t = 0.0) {
  const Kinematics k = arm_kinematics(m, t);
  const MeshStatus s = mesh_status(m, k.L.q, k.L.qd);
  System sys(m);
  BandMatrix Kb(m.dofs);
  assemble_mass(m, s, sys.M);
  assemble_dkf(m, k, s, sys);
  assemble_bending(m, s, Kb);
  return {dense(sys.M), dense(sys.K), dense(Kb), sys.f.head(s.active_dofs)};
}

// Lowest `count` frequencies of the assembled M, K (K symmetric here: no sliding). [rad/s]
Vec frequencies(const Assembled& a, int count) {
  REQUIRE((a.K - a.K.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * a.K.cwiseAbs().maxCoeff());
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(a.K, a.M);
  return es.eigenvalues().head(count).cwiseSqrt();
}

json held(double L, const std::vector<std::string>& sets, V2 g) {
  json j = test::held_case(L);
  j["formulation"] = "consistent";
  j["gravity"] = {g[0], g[1]};
  apply_overrides(j, sets);
  return j;
}

}  // namespace

TEST_CASE("gravity: a horizontal cantilever sags q L^4 / (8 EI) under its own weight, the free segment exactly") {
  // Independent: Euler-Bernoulli beam theory (K q = f of the assembled system
  // at a fixed hub, theta = 0). Cubic Hermite elements carry a uniform load's
  // nodal values exactly, and so does the free segment (a Hermite element of
  // the free length): measured worst rel 2.2e-14 (tip), and the slope
  // q L^3 / (6 EI). The full-length transition element loads its whole
  // length l, inside the hub too, and bends over its free length: measured
  // -0.54% (L = 2.0, n = 4), +0.088% (n = 7), +32% (L = 0.5, n = 4), +1.9% (n = 7),
  // exact with the exit on a node (L = 1.8, n = 4).
  const double g = 9.81;
  for (double L : {1.8, 2.0, 0.5})
    for (int n : {4, 7})
      for (std::string te : {"free_segment", "full_length"}) {
        const Model m = test::model_of(held(L, {"beam.elements=" + std::to_string(n), "beam.transition_element=" + te},
                                            {0.0, -g}));
        const Assembled a = assembled(m);
        const Vec q = a.K.lu().solve(a.f);
        const double exact = -m.beam.mass_per_length * g * std::pow(L, 4) / (8 * m.beam.EI);
        const double err = q[q.size() - 2] / exact - 1;
        INFO("L = " << L << " n = " << n << " " << te << ": tip rel err " << err);
        if (te == "free_segment") {
          CHECK(std::abs(err) < 2e-13);
          CHECK(q[q.size() - 1] == doctest::Approx(exact * 4 / (3 * L)).epsilon(2e-13));
        } else {
          CHECK(std::abs(err) < 0.4);
        }
      }
}

TEST_CASE("gravity: a hanging beam of small EI vibrates as the hanging chain, w_k = (j_0k / 2) sqrt(g / L)") {
  // Independent: the hanging chain (j_01 = 2.404826, j_02 = 5.520078). The
  // hub points down (theta1 = -pi/2), gravity along the beam: only the
  // tension rho g (L - x) from K_g stiffens it laterally, EI = 1e-6 N m^2
  // (EI / (rho g L^3) = 4e-9). The clamp's zero slope costs one element's
  // length: the frequency error is first order in 1 / n, measured +1.83e-3
  // (n = 64), +0.92e-3 (n = 128) for both modes; their Richardson
  // extrapolation 2 w_128 - w_64 is within rel 5.1e-6 (mode 1), 5.6e-6 (mode 2).
  const double g = 9.81, L = 1.8;
  const double j0[2] = {2.404825557695773, 5.520078110286311};
  Vec w[2];
  for (int r = 0; r < 2; ++r) {
    const Model m = test::model_of(held(L, {"beam.elements=" + std::to_string(64 << r), "beam.EI=1e-6",
                                            "joints.theta1.profile=hold", "joints.theta1.start=" + num(-kPi / 2)},
                                        {0.0, -g}));
    w[r] = frequencies(assembled(m), 2);
  }
  for (int k = 0; k < 2; ++k) {
    const double chain = 0.5 * j0[k] * std::sqrt(g / L);
    const double e64 = w[0][k] / chain - 1, e128 = w[1][k] / chain - 1, ex = (2 * w[1][k] - w[0][k]) / chain - 1;
    INFO("mode " << k + 1 << ": rel to the chain " << e64 << " (n = 64), " << e128 << " (n = 128), extrapolated " << ex);
    CHECK(e64 == doctest::Approx(1.83e-3).epsilon(0.1));
    CHECK(e128 == doctest::Approx(0.92e-3).epsilon(0.1));
    CHECK(std::abs(ex) < 5e-5);
  }
}

// ------------------------------------------------------ check 4: buckling

namespace {

// Lowest load factor lambda of K_b + lambda K_g(T) = singular for a clamped
// (x = 0) free (x = L) beam under the axial force T(x) (tension positive),
// own Hermite elements and quadrature, p elements.
double buckling_factor(double L, double EI, const std::function<double(double)>& T, int p = 24) {
  const double l = L / p;
  const Hermite h(l);
  const int N = 2 * p;
  Mat Kb = Mat::Zero(N, N), Kg = Mat::Zero(N, N);
  for (int e = 0; e < p; ++e) {
    const Eigen::Matrix4d kb = integrate(0.0, l, [&](double x) -> Eigen::Matrix4d {
      return EI * h.at(x, 2) * h.at(x, 2).transpose();
    });
    const Eigen::Matrix4d kg = integrate(0.0, l, [&](double x) -> Eigen::Matrix4d {
      return T(e * l + x) * h.at(x, 1) * h.at(x, 1).transpose();
    });
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const int r = 2 * e - 2 + a, c = 2 * e - 2 + b;  // node 0 clamped
        if (r >= 0 && c >= 0) Kb(r, c) += kb(a, b), Kg(r, c) += kg(a, b);
      }
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(Kb, -Kg);
  return es.eigenvalues()[0];
}

// A standing beam (hub pointing up, gravity down the beam): every load compressive.
Model standing(double L, double rho, double me) {
  return test::model_of(held(L, {"beam.elements=16", "beam.mass_per_length=" + num(rho),
                                 "beam.end_mass=" + num(me),
                                 "joints.theta1.profile=hold", "joints.theta1.start=" + num(kPi / 2)},
                             {0.0, -9.81}));
}

}  // namespace

TEST_CASE("buckling: own FE gives q_cr L^3 = 7.8373 EI and P_cr = pi^2 EI / (4 L^2)") {
  // Validates the reference used below (literature: Timoshenko & Gere,
  // 7.837 for self-weight). Measured at p = 24 elements: q_cr L^3 / EI =
  // 7.8373487 (p = 16, 32, 64 agree to 1e-6), P_cr rel 2.5e-8.
  const double L = 1.8, EI = 756.65;
  const double q_cr = buckling_factor(L, EI, [&](double x) { return -(L - x); });
  const double P_cr = buckling_factor(L, EI, [](double) { return -1.0; });
  CHECK(q_cr * L * L * L / EI == doctest::Approx(7.83735).epsilon(1e-6));
  CHECK(P_cr * L * L / EI == doctest::Approx(kPi * kPi / 4).epsilon(2.5e-7));
}

TEST_CASE("buckling: exit_axial_load's Dunkerley ratio against the eigenvalue of bending vs geometric stiffness") {
  // Standing beam (hub up, gravity down the beam), L = 1.8: self-weight only,
  // tip load only (rho = 1e-6 kg/m, 2 kg end mass) and both (4.015 kg/m,
  // 2 kg). Reference: the buckling eigenvalue lambda under that exact load
  // distribution (own FE above), ratio_ref = 1 / lambda. Measured
  // ratio / ratio_ref - 1: self-weight +4.45e-5 (7.837 for 7.83735), tip
  // +4.1e-8, both +1.43% (Dunkerley's lower bound on the critical load is
  // an upper one on the ratio).
  const double L = 1.8, g = 9.81;
  struct Mix {
    double rho, me, lo, hi;
  };
  for (const Mix& c : {Mix{4.015, 0.0, 4e-5, 5e-5}, Mix{1e-6, 2.0, -4e-7, 4e-7}, Mix{4.015, 2.0, 0.0014, 0.02}}) {
    const Model m = standing(L, c.rho, c.me);
    const AxialLoad a = exit_axial_load(m, arm_kinematics(m, 0.0));
    const double load = (c.me + c.rho * L) * g;
    const double lambda = buckling_factor(L, m.beam.EI, [&](double x) { return -(c.me * g + c.rho * g * (L - x)); });
    const double ex = a.buckling_ratio * lambda - 1;
    INFO("rho " << c.rho << " m_e " << c.me << ": ratio " << a.buckling_ratio << ", 1 / lambda " << 1 / lambda
                << ", excess " << ex << ", critical " << a.critical);
    CHECK(a.tension == doctest::Approx(-load).epsilon(1e-12));
    CHECK(ex >= c.lo);
    CHECK(ex <= c.hi);
    // The critical load for this mix is the compression over the ratio: lambda's, less the excess.
    CHECK(a.critical * (1 + ex) == doctest::Approx(lambda * load).epsilon(1e-12));
  }
}

TEST_CASE("buckling: the product's geometric stiffness under self-weight buckles at q L^3 = 7.8373 EI") {
  // The product's K of a standing beam split as K_b (assemble_bending) and
  // K_g = K - K_b: their eigenvalue, as q_cr L^3 / EI, against the own FE.
  // Exit on a node (L = 1.8): the same mesh (n / 2 free elements) gives the
  // same value, measured rel 3.6e-12 (n = 16), 2.6e-10 (n = 64, eigen-solver
  // round-off); exit inside an element (L = 2.0, free segment, n = 64) against
  // the converged own FE (p = 64): measured rel 3.0e-8.
  for (double L : {1.8, 2.0})
    for (int n : {16, 64}) {
      if (L == 2.0 && n == 16) continue;
      const Model m = test::model_of(held(L, {"beam.elements=" + std::to_string(n), "joints.theta1.profile=hold",
                                              "joints.theta1.start=" + num(kPi / 2)},
                                          {0.0, -9.81}));
      const Assembled a = assembled(m);
      Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(a.Kb, -(a.K - a.Kb));
      const double q = m.beam.mass_per_length * 9.81 * es.eigenvalues()[0];
      const double ref = buckling_factor(L, m.beam.EI, [&](double x) { return -(L - x); }, L == 1.8 ? n / 2 : 64);
      INFO("L = " << L << " n = " << n << ": q_cr L^3 / EI = " << q * L * L * L / m.beam.EI << ", own FE "
                  << ref * L * L * L / m.beam.EI << ", rel " << q / ref - 1);
      CHECK(std::abs(q / ref - 1) < (L == 2.0 ? 3e-7 : 2.5e-9));
    }
}

// ---------------------------------------------------------- check 5: spin

namespace {

// First in-plane frequency of a uniform cantilever clamped at radius R on a
// hub spinning at W (centrifugal tension, spin softening -W^2 rho u):
// Rayleigh-Ritz on x^2 P_k(2x/L - 1), k < p, own quadrature. [rad/s]
double ritz_spin(double L, double R, double rho, double EI, double W, int p = 10) {
  static const Rule r = gauss(16);
  auto basis = [&](double x, int d) {
    Vec P(p), dP(p), ddP(p);
    const double z = 2 * x / L - 1;
    for (int k = 0; k < p; ++k) {
      if (k == 0) P[k] = 1, dP[k] = 0, ddP[k] = 0;
      else if (k == 1) P[k] = z, dP[k] = 1, ddP[k] = 0;
      else {
        P[k] = ((2 * k - 1) * z * P[k - 1] - (k - 1) * P[k - 2]) / k;
        dP[k] = dP[k - 2] + (2 * k - 1) * P[k - 1];
        ddP[k] = ddP[k - 2] + (2 * k - 1) * dP[k - 1];
      }
    }
    const double c = 2 / L;  // dz/dx
    if (d == 0) return Vec(x * x * P);
    if (d == 1) return Vec(2 * x * P + x * x * c * dP);
    return Vec(2 * P + 4 * x * c * dP + x * x * c * c * ddP);
  };
  const Mat M = integrate(0.0, L, [&](double x) -> Mat { return rho * basis(x, 0) * basis(x, 0).transpose(); }, r);
  const Mat K = integrate(0.0, L, [&](double x) -> Mat {
    const double T = rho * W * W * (R * (L - x) + 0.5 * (L * L - x * x));
    return EI * basis(x, 2) * basis(x, 2).transpose() + T * basis(x, 1) * basis(x, 1).transpose();
  }, r) - W * W * M;
  Eigen::GeneralizedSelfAdjointEigenSolver<Mat> es(K, M);
  return std::sqrt(es.eigenvalues()[0]);
}

}  // namespace

TEST_CASE("spin: own Rayleigh-Ritz gives the cantilever's 1.87510 and Southwell's 1.193 at zero hub radius") {
  // Validates the reference below (Southwell coefficient of the first mode
  // of a uniform cantilever, zero hub radius: 1.193). Measured: w0 rel
  // 1.4e-9 (p = 10 functions; p = 6 .. 12 agree to 6 digits at W = 10 rad/s),
  // (w^2 - w0^2) / W^2 + 1 at W = 0.01 w0: 1.19334.
  const double L = 1.8, rho = 4.015, EI = 756.65;
  const double w0 = ritz_spin(L, 0, rho, EI, 0.0);
  CHECK(w0 == doctest::Approx(std::pow(1.87510407, 2) * std::sqrt(EI / (rho * std::pow(L, 4)))).epsilon(1.5e-8));
  const double W = 0.01 * w0, w = ritz_spin(L, 0, rho, EI, W);
  const double Ks = (w * w - w0 * w0) / (W * W) + 1;
  INFO("Southwell coefficient " << Ks);
  CHECK(Ks == doctest::Approx(1.193).epsilon(1e-3));
}

TEST_CASE("spin: the product's first in-plane frequency at constant theta_dot against Rayleigh-Ritz") {
  // Fixed free length, constant rate W = 10 rad/s (w0 = 14.9 rad/s at
  // L = 1.8): hub radius R = L_h = 0.2 (theta2 turning, shoulder still),
  // R = 0 (no hub length, no shoulder) and R = l_s + L_h = 1.2 (theta1
  // turning the whole arm, theta2 = 0); exit on a node (L = 1.8) and inside
  // an element (L = 2.0). The product's w^2 = eig(K, M) of the assembled
  // system (K_b + K_g - W^2 M) at n = 64 against the Ritz value at the same
  // R, W: measured rel 1.1e-8 .. 1.6e-8 (n = 16: 2.6e-6 .. 4.2e-6). The
  // implied coefficients (w^2 - w0^2) / W^2 + 1: 1.187 (R = 0), 1.361 (0.2), 2.227 (1.2).
  struct Spin {
    double L, Lh, ls;
    const char* joint;
  };
  const double W = 10.0;
  for (const Spin& c : {Spin{1.8, 0.2, 1.0, "theta2"}, Spin{1.8, 0.0, 0.0, "theta2"}, Spin{1.8, 0.2, 1.0, "theta1"},
                        Spin{2.0, 0.2, 1.0, "theta2"}, Spin{2.0, 0.2, 1.0, "theta1"}}) {
    const std::string jn = c.joint;
    const Model m = test::model_of(held(c.L, {"beam.elements=64", "hub.length=" + num(c.Lh),
                                              "arm.shoulder_length=" + num(c.ls), "joints." + jn + ".profile=constant_rate",
                                              "joints." + jn + ".start=0", "joints." + jn + ".rate=" + num(W)},
                                          {0.0, 0.0}));
    const double R = jn == "theta1" ? c.ls + c.Lh : c.Lh;
    const double w = frequencies(assembled(m), 1)[0];
    const double ref = ritz_spin(c.L, R, m.beam.mass_per_length, m.beam.EI, W);
    INFO(jn << " L = " << c.L << " R = " << R << ": " << w << " rad/s, Ritz " << ref << " (rel " << w / ref - 1 << ")");
    CHECK(std::abs(w / ref - 1) < 1.5e-7);
  }
}
