// Energy: conservation at fixed length, and the energy identity of a beam
// sliding out of a fixed hub: d/dt E_free = -1/2 EI V w''(exit)^2.
#include <doctest/doctest.h>

#include <cmath>
#include <map>

#include "core/assemble.hpp"
#include "core/shape.hpp"
#include "tests/support.hpp"

using namespace slidelink;

TEST_CASE("fixed length, fixed hub: energy is conserved (gen-alpha rho_inf=1: rel 1e-13, dopri5 rtol 1e-10: rel 2e-11 .. 3e-10)") {
  // Max |E / E(0) - 1| over 2 s. Measured: generalized-alpha 4.7e-15 ..
  // 8.8e-15 (round-off); dopri5 paper 7.1e-11 (L = 1.8), 2.8e-11 (2.0),
  // consistent 7.1e-11, 2.8e-12.
  const std::map<std::string, double> dopri_tol = {
      {"paper 1.8", 3e-10}, {"paper 2", 1.5e-10}, {"consistent 1.8", 3e-10}, {"consistent 2", 2e-11}};
  for (std::string form : {"paper", "consistent"})
    for (double L : {1.8, 2.0}) {
      for (std::string method : {"generalized_alpha", "dopri5"}) {
        const Model m = test::model_of(test::held_case(L),
                                       {"formulation=" + form, "duration=2",
                                        "solver.method=" + method, "solver.rho_inf=1",
                                        "solver.dt=1e-3", "solver.rtol=1e-10", "solver.atol=1e-13",
                                        "beam.end_mass=1.5"});
        const test::Trace tr = test::run_trace(m, 0.01, true);
        REQUIRE(tr.result.ok);
        double drift = 0;
        for (double e : tr.energy) drift = std::max(drift, std::abs(e / tr.energy.front() - 1));
        INFO(form << " L=" << L << " " << method << " drift " << drift);
        CHECK(drift < (method == "dopri5" ? dopri_tol.at(form + (L == 2.0 ? " 2" : " 1.8")) : 1e-13));
      }
    }
}

namespace {
// Mismatch of the energy balance over the run, relative to the energy that flowed out.
double energy_identity_mismatch(int n, const std::string& element, double* flowed = nullptr) {
  const double V = 0.3;
  const Model m = test::model_of(
      test::paper_case(), {"formulation=consistent", "beam.elements=" + std::to_string(n), "duration=3",
                           "solver.method=generalized_alpha", "solver.rho_inf=1", "solver.dt=2e-5", "solver.release_length=1e-7",
                           "solver.quasi_static_length=0", "beam.transition_element=" + element});
  std::vector<double> E, F;
  const double dt = 1e-4;
  simulate(m, dt, [&](const Sample& s) {
    E.push_back(elastic_energy(m, *s.mesh, *s.q, *s.qd, s.kin->L.qd));
    const double s_exit = m.beam.length - s.kin->L.q + 1e-10;
    const double curv = shape_at(m, *s.q, s_exit, s.kin->L.q).curv;
    F.push_back(-0.5 * m.beam.EI * V * curv * curv);
  });
  double integral = 0;
  for (size_t i = 1; i < F.size(); ++i) integral += 0.5 * dt * (F[i] + F[i - 1]);
  if (flowed) *flowed = integral;
  return std::abs((E.back() - E.front()) - integral) / std::abs(integral);
}
}  // namespace

TEST_CASE("consistent formulation, constant-speed deployment: dE/dt = -1/2 EI V w''(exit)^2, mismatch shrinking with n") {
  // The paper's transition element satisfies the identity exactly in
  // semi-discrete form (its energy changes only through K(eps)): what is left
  // is time integration, measured 2.8e-5 (n=4), 2.5e-5 (n=8), 7.4e-6 (n=16).
  // The free segment satisfies it to a discretisation error of order ~2 in
  // n: measured 1.0e-3 (n=4), 2.1e-4 (n=8), 6.6e-5 (n=16).
  const std::map<int, double> full_tol = {{4, 8e-5}, {8, 8e-5}, {16, 3e-5}};
  const std::map<int, double> segment_tol = {{4, 2e-3}, {8, 5e-4}, {16, 1.5e-4}};
  for (std::string element : {"full_length", "free_segment"}) {
    double prev = 1e9;
    for (int n : {4, 8, 16}) {
      double flowed = 0;
      const double mis = energy_identity_mismatch(n, element, &flowed);
      INFO(element << " n = " << n << ": energy out " << flowed << " J, mismatch " << mis);
      CHECK(flowed < 0.0);
      CHECK(mis < (element == "full_length" ? full_tol : segment_tol).at(n));
      CHECK(mis <= prev);
      prev = mis;
    }
  }
}
