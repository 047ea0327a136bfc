// run and info: the simulator's own commands.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "core/convergence.hpp"
#include "core/csv.hpp"
#include "core/load.hpp"
#include "core/modal.hpp"
#include "core/simulate.hpp"
#include "core/statics.hpp"

namespace slidelink::app {

namespace {

struct RunArgs {
  std::string case_path, csv;
  std::vector<std::string> sets;
  bool quiet = false;
  bool error_estimate = false;
};

int run(const RunArgs& a) {
  int code = ok;
  const std::optional<Model> loaded = load("slidelink run", a.case_path, a.sets, code);
  if (!loaded) return code;
  const Model& m = *loaded;
  const std::string out = a.csv.empty() ? "out/" + m.name + ".csv" : a.csv;
  CsvTrace trace(m);
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = simulate(m, m.output_interval, [&](const Sample& s) { trace.add(s); });
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok) {
    std::fprintf(stderr, "slidelink: %s (no CSV written)\n", r.failure.c_str());
    return numerical_failure;
  }
  try {
    write_file_atomic(out, trace.text());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slidelink: error: %s\n", e.what());
    return io_error;
  }
  if (a.error_estimate) {
    // Re-runs the case at dt/2, dt/4 (or tighter rtol) and 2n, 4n: ~8x the run.
    const ErrorEstimate e = estimate_errors(m);
    std::fputs(describe(e).c_str(), stderr);
    if (!e.ok) return numerical_failure;
  }
  if (r.buckling_ratio > 1.0)
    std::fprintf(stderr,
                 "slidelink: warning: axial compression reached %.3g x the buckling load at t = %.6g s "
                 "(linear theory beyond its range)\n",
                 r.buckling_ratio, r.buckling_t);
  if (!a.quiet && out != "-") {
    std::string newton;  // the implicit Runge-Kutta stage solves, when there were any
    if (r.stats.newton_iters > 0 || r.stats.direct_solves > 0)
      newton = ", " + std::to_string(r.stats.newton_iters) + " Newton sweeps, " +
               std::to_string(r.stats.direct_solves) + " direct stage solves";
    char disc[96];
    if (m.beam.discretisation == Discretisation::spectral)
      std::snprintf(disc, sizeof disc, "spectral, %d modes, Radau IIA %d stages", m.beam.modes, m.solver.stages);
    else
      std::snprintf(disc, sizeof disc, "%s, n=%d", to_string(m.solver.method), m.beam.elements);
    std::fprintf(stderr, "%s: %ld rows -> %s  (%s, %s; %ld steps, %ld rejected%s, %.2f ms)\n", m.name.c_str(),
                 trace.rows(), out.c_str(), to_string(m.formulation), disc, r.stats.steps, r.stats.rejected,
                 newton.c_str(), ms);
  }
  return ok;
}

int info(const std::string& path, const std::vector<std::string>& sets) {
  int code = ok;
  const std::optional<Model> loaded = load("slidelink info", path, sets, code);
  if (!loaded) return code;
  const Model& m = *loaded;
  const JointValue slide0 = evaluate(m.slide, 0.0);
  const double L0 = slide0.q;
  const MeshStatus s = mesh_status(m, L0, slide0.qd);
  std::printf("case         %s\n", m.name.c_str());
  if (!m.description.empty()) std::printf("description  %s\n", m.description.c_str());
  std::printf("formulation  %s\nsolver       %s (dt %g s, rtol %g, atol %g, rho_inf %g)\n",
              to_string(m.formulation), to_string(m.solver.method), m.solver.dt, m.solver.rtol,
              m.solver.atol, m.solver.rho_inf);
  std::printf("beam         L_t %g m, rho %g kg/m, EI %g N m^2, end mass %g kg\n", m.beam.length,
              m.beam.mass_per_length, m.beam.EI, m.beam.end_mass);
  if (m.beam.discretisation == Discretisation::spectral)
    std::printf("discretisation  spectral reference: %d integrated Legendre functions in eta = x / L, "
                "Radau IIA with %d stages (the mesh below is not used)\n",
                m.beam.modes, m.solver.stages);
  std::printf("mesh         %d elements of %g m, %d nodes, %d DOFs; release length %g m\n",
              m.beam.elements, m.element_length, m.nodes, m.dofs, m.solver.release_length);
  std::printf("transition   %s element; quasi-static below %g m of free length (%g m while deploying)\n",
              to_string(m.beam.transition), m.solver.quasi_static_length, m.solver.quasi_static_deploy_length);
  std::printf("hub          L_h %g m; shoulder %g m\n", m.hub.length, m.arm.shoulder_length);
  std::printf("t = 0        free length %g m, %d active DOFs\n", L0, s.active_dofs);
  std::printf("node status at t = 0 (x1 - L_h per node):\n");
  for (int j = 0; j < m.nodes; ++j) {
    const double p = node_past_exit(m, j, L0);
    const char* st = j >= s.first_active ? "free" : "frozen";
    std::printf("  node %3d  %+9.4f m  %s\n", j + 1, p, st);
  }
  if (s.transition >= 0)
    std::printf("t = 0        transition element %d, free length %g m\n", s.transition + 1, s.transition_free);
  else
    std::printf("t = 0        no transition element\n");
  const Eigen::VectorXd w = natural_frequencies(m, L0, 3);
  std::printf("frequencies  (bending, t = 0):");
  for (int i = 0; i < w.size(); ++i) std::printf("  %.5g rad/s (%.4g Hz)", w[i], w[i] / (2 * M_PI));
  if (m.initial_tip_deflection != 0.0) {
    const ModalContent c = initial_modal_content(m);
    if (c.tip.size() > 0) {
      std::printf("\ninitial shape modes with more than 1e-3 / 1e-4 / 1e-5 / 1e-6 of the tip deflection reach");
      for (double e : {1e-3, 1e-4, 1e-5, 1e-6}) std::printf(" %s%.5g", e == 1e-3 ? "" : "/ ", c.fastest_above(e));
      const int top = static_cast<int>(c.tip.size()) - 1;
      std::printf(" rad/s (the mesh's top mode: %.5g rad/s, %.2g of it)", c.omega[top],
                  std::abs(c.tip[top] / c.tip.sum()));
    }
  }
  if (m.drives[2].free) {
    std::printf("\nnode crossings: found during the run (the slide is force-driven)\n");
  } else {
    std::printf("\nnode crossings (%zu; exit + release length and quasi-static limit):", m.mesh_events.size());
    for (double t : m.mesh_events) std::printf(" %.6g", t);
    std::printf(" s\n");
  }
  if (!m.profile_breaks.empty()) {
    std::printf("motion starts/stops (segments end there too):");
    for (double t : m.profile_breaks) std::printf(" %.6g", t);
    std::printf(" s\n");
  }
  return ok;
}

}  // namespace

void register_core_commands(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* r = app.add_subcommand("run", "simulate a case and write its CSV trace");
  r->add_option("case", a->case_path, "case file (JSON)")->required();
  r->add_option("--csv", a->csv, "output CSV (default out/<name>.csv; - for stdout)");
  r->add_option("--set", a->sets, "override a scalar key: --set beam.elements=16")->take_all();
  r->add_flag("-q,--quiet", a->quiet, "no summary line on stderr");
  r->add_flag("--error-estimate", a->error_estimate,
              "also estimate this run's time-integration and discretisation error (re-runs it, ~8x cost)");
  r->callback([a, &exit_code] { exit_code = run(*a); });

  auto ip = std::make_shared<RunArgs>();
  CLI::App* i = app.add_subcommand("info", "print the compiled model: mesh, status, frequencies, crossings");
  i->add_option("case", ip->case_path, "case file (JSON)")->required();
  i->add_option("--set", ip->sets, "override a scalar key")->take_all();
  i->callback([ip, &exit_code] { exit_code = info(ip->case_path, ip->sets); });
}

}  // namespace slidelink::app
