// The command line as a whole: argument vector -> exit status (main.cpp, fuzz/fuzz_cli.cpp).
#include <cstdio>

#include "app/commands.hpp"
#ifdef SLIDELINK_HAVE_SUNDIALS
#include "sundials/cvode_integrator.hpp"
#endif

namespace slidelink::app {

int run_cli(int argc, char** argv) {
#ifdef SLIDELINK_HAVE_SUNDIALS
  register_sundials_integrators();  // before any case is loaded: the loader checks solver.method
#endif
  CLI::App app{"slidelink: finite element simulation of a flexible link sliding through a "
               "prismatic joint on a planar arm (Al-Bedoor & Khulief 1997)"};
  app.require_subcommand(1);
  int exit_code = slidelink::app::ok;
  slidelink::app::register_converge_commands(app, exit_code);
  slidelink::app::register_core_commands(app, exit_code);
  slidelink::app::register_sweep_commands(app, exit_code);
#ifdef SLIDELINK_HAVE_RENDER
  slidelink::app::register_render_commands(app, exit_code);
  slidelink::app::register_serve_command(app, exit_code);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : slidelink::app::bad_input;
  } catch (const std::bad_alloc&) {  // a size that the loader's limits did not foresee
    std::fprintf(stderr, "slidelink: error: out of memory (nothing written)\n");
    return slidelink::app::io_error;
  } catch (const std::exception& e) {  // never an abort: one line, a documented status
    std::fprintf(stderr, "slidelink: error: %s (nothing written)\n", e.what());
    return slidelink::app::io_error;
  }
  return exit_code;
}

}  // namespace slidelink::app
