// Every CSV column read back by its header name and checked against a value
// computed without the simulator's code (issue 29's audit, docs/joint-forces.md):
// the joint profiles and the arm's geometry written out here, the node
// positions of the mesh, the axial-force law written out, the joint power
// integrated here, and the spectral reference (core/spectral, which shares no
// code with the FE model) for the elastic and inverse-dynamics columns.
// fig10 configuration 1 with its end mass: theta1 and theta2 move in opposite
// directions, so a torque1 / torque2 swap changes the joint power.
#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/convergence.hpp"
#include "core/csv.hpp"
#include "core/load.hpp"
#include "tests/rigid_arm.hpp"
#include "tests/support.hpp"

using namespace slidelink;

namespace {

// A CSV's columns by header name.
using CsvColumns = std::map<std::string, std::vector<double>>;
CsvColumns parse_csv_columns(const std::string& text) {
  std::istringstream in(text);
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::istringstream h(line); std::getline(h, cell, ',');) names.push_back(cell);
  CsvColumns c;
  while (std::getline(in, line)) {
    std::istringstream r(line);
    for (size_t i = 0; i < names.size() && std::getline(r, cell, ','); ++i) c[names[i]].push_back(std::stod(cell));
  }
  return c;
}

CsvColumns run_csv_columns(const Model& m) {
  CsvTrace csv(m);
  REQUIRE(simulate(m, m.output_interval, [&](const Sample& s) { csv.add(s); }).ok);
  return parse_csv_columns(csv.text());
}

const std::vector<std::string> kCsvFig10 = {"formulation=consistent", "duration=5", "output.interval=0.01"};

}  // namespace

TEST_CASE("CSV columns by name: kinematic and geometric columns against the profiles, the arm and the mesh written out") {
  const Model m = load_case(test::repo_path("cases/fig10_config1_forward_endmass.json"), [] {
    auto s = kCsvFig10;
    s.push_back("beam.elements=16");
    return s;
  }());
  const CsvColumns c = run_csv_columns(m);
  REQUIRE(c.at("t").size() == 501);
  // The case's profiles (case-format: cycloidal over 4 s).
  const test::Cycloid th1{0.0, M_PI / 2, 4.0}, th2{0.0, -M_PI / 2, 4.0}, slide{1.8, 1.0, 4.0};
  const double ls = 1.0, Lh = 0.2, Lt = 3.6, l = Lt / 16, release = m.solver.release_length;
  for (size_t i = 0; i < c.at("t").size(); ++i) {
    const double t = 0.01 * static_cast<double>(i);
    CAPTURE(t);
    REQUIRE(c.at("t")[i] == doctest::Approx(t).epsilon(1e-12));
    const double a = th1.at(t)[0], b = th2.at(t)[0], L = slide.at(t)[0], th = a + b, w = c.at("tip_deflection")[i];
    CHECK(c.at("free_length")[i] == doctest::Approx(L).epsilon(1e-9));
    CHECK(c.at("theta1")[i] == doctest::Approx(a).epsilon(1e-9).scale(1.0));
    CHECK(c.at("theta2")[i] == doctest::Approx(b).epsilon(1e-9).scale(1.0));
    CHECK(c.at("theta")[i] == doctest::Approx(th).epsilon(1e-9).scale(1.0));
    CHECK(c.at("hub_x")[i] == doctest::Approx(ls * std::cos(a)).epsilon(1e-9).scale(1.0));
    CHECK(c.at("hub_y")[i] == doctest::Approx(ls * std::sin(a)).epsilon(1e-9).scale(1.0));
    // The tip: hub-frame (L_h + L, w), the linear model's position (no shortening).
    CHECK(c.at("tip_x")[i] == doctest::Approx(ls * std::cos(a) + (Lh + L) * std::cos(th) - w * std::sin(th)).epsilon(1e-9).scale(1.0));
    CHECK(c.at("tip_y")[i] == doctest::Approx(ls * std::sin(a) + (Lh + L) * std::sin(th) + w * std::cos(th)).epsilon(1e-9).scale(1.0));
    // The transition element: the one whose outer node is the first past the exit by more than the
    // release length (node j at x1 = L_h + L - L_t + (j - 1) l); its free length that node's distance.
    int first = 1;
    while (first <= 17 && !(Lh + L - Lt + (first - 1) * l - Lh > release)) ++first;
    CHECK(c.at("transition_element")[i] == first - 1);
    CHECK(c.at("transition_free_length")[i] == doctest::Approx(L - Lt + (first - 1) * l).epsilon(1e-9).scale(1.0));
    // The tension at the exit from the axial inertia of everything outboard (physics: rho over
    // [L_h, L_h + L] and the end mass at the tip), A = L'' + o''.e1.
    const test::V3 pa = th1.at(t), pb = th2.at(t), pL = slide.at(t);
    const double wd = pa[1] + pb[1];
    const Eigen::Vector2d odd = ls * Eigen::Vector2d(-pa[2] * std::sin(a) - pa[1] * pa[1] * std::cos(a),
                                                     pa[2] * std::cos(a) - pa[1] * pa[1] * std::sin(a));
    const double A = pL[2] + odd.dot(Eigen::Vector2d(std::cos(th), std::sin(th))), Se = Lh + L;
    const double tension = 4.015 * (0.5 * wd * wd * (Se * Se - Lh * Lh) - A * L) + 2.0 * (wd * wd * Se - A);
    CHECK(c.at("exit_axial_force")[i] == doctest::Approx(tension).epsilon(1e-8).scale(1.0));
  }
}

TEST_CASE("CSV columns by name: elastic and inverse-dynamics columns against the spectral reference, the joint power integrated here") {
  const CsvColumns sp = run_csv_columns(load_case(test::repo_path("cases/fig10_config1_forward_endmass.json"), [] {
    auto s = kCsvFig10;
    s.push_back("beam.discretisation=spectral");
    s.push_back("solver.rtol=1e-10");
    return s;
  }()));
  for (const std::string n : {"4", "32"}) {
    CAPTURE(n);
    const Model m = load_case(test::repo_path("cases/fig10_config1_forward_endmass.json"), [&] {
      auto s = kCsvFig10;
      s.push_back(std::string("beam.elements=") + n);
      return s;
    }());
    const CsvColumns c = run_csv_columns(m);
    // Measured (n = 4 / 32, of each column's peak, max over the run): see the MESSAGE lines.
    for (const char* col : {"tip_deflection", "tip_slope", "elastic_energy", "torque1", "torque2", "slide_force", "energy"}) {
      const ErrorMetrics e = error_metrics(c.at(col), sp.at(col));
      const double pk = e.peak_ref, mx = e.max_abs / pk, rms = e.rms / pk;
      MESSAGE("n = " << n << " " << std::string(col) << ": FE - spectral rms " << rms << ", max " << mx << " of peak " << pk);
      CHECK(rms < 2e-3);
      CHECK(mx < 2e-2);
    }
    // joint_work is the trapezoidal integral of the CSV's own forces times the profiles' rates.
    const test::Cycloid th1{0.0, M_PI / 2, 4.0}, th2{0.0, -M_PI / 2, 4.0}, slide{1.8, 1.0, 4.0};
    const size_t rows = c.at("t").size();
    std::vector<double> W(rows, 0.0);
    double P_last = 0.0, worst = 0.0, work = 0.0, balance = 0.0;
    for (size_t i = 0; i < rows; ++i) {
      const double t = c.at("t")[i];
      const double P = c.at("torque1")[i] * th1.at(t)[1] + c.at("torque2")[i] * th2.at(t)[1] +
                       c.at("slide_force")[i] * slide.at(t)[1];
      if (i > 0) W[i] = W[i - 1] + 0.5 * (P + P_last) * 0.01;
      P_last = P;
      worst = std::max(worst, std::abs(W[i] - c.at("joint_work")[i]));
      work = std::max(work, std::abs(W[i]));
      // The power balance: energy changes by the joints' work.
      balance = std::max(balance, std::abs(c.at("energy")[i] - c.at("energy")[0] - c.at("joint_work")[i]));
    }
    MESSAGE("n = " << n << ": joint work up to " << work << " J, |E - E0 - W| up to " << balance << " J");
    CHECK(balance < 1e-4 * work);  // measured 2.3e-5 (quadrature's O(dt^2) at 10 ms and the mesh events)
    CHECK(work > 1.0);
    CHECK(worst < 1e-9 * work);
  }
}
