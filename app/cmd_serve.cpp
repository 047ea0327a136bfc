// slidelink serve's command line (issue 15). The server itself is in the
// render module (serve/), opened only when the command runs.
#include <memory>

#include "app/commands.hpp"
#include "app/serve_args.hpp"

namespace slidelink::app {

void register_serve_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ServeArgs>();
  CLI::App* c = app.add_subcommand(
      "serve",
      "the live scene and its controls in a browser: prints one line, serving http://127.0.0.1:PORT/?token=TOKEN,\n"
      "then serves until SIGINT or SIGTERM (exit 0). The token is needed on every request (then kept in a cookie).");
  c->add_option("case", a->case_path, "case file (JSON)")->required();
  c->add_option("--port", a->port, "TCP port (0: any free one)")->capture_default_str();
  c->add_option("--bind", a->bind, "address to listen on (anything but loopback sends the token in clear: a warning)")->capture_default_str();
  c->add_option("--out", a->out, "directory for recordings (CSV, MP4, case JSON)")->capture_default_str();
  c->add_option("--frames", a->frames, "compression of whole frames: jpeg or png")->capture_default_str();
  c->add_option("--deltas", a->deltas, "on: after the first, only the changed tiles of a frame (raw, deflated); off: whole frames")
      ->capture_default_str();
  c->add_option("--quality", a->quality, "JPEG quality, 1-100")->capture_default_str();
  c->add_option("--request-timeout", a->request_timeout,
                 "seconds a request's headers and body may take to arrive (then the connection is closed)")
      ->capture_default_str();
  c->add_option("--max-client-connections", a->max_client_connections,
                "connections open at once from one address (loopback counts as one); the oldest idle goes first")
      ->capture_default_str();
  c->add_option("--max-run-mb", a->max_run_mb, "memory one run may hold (frames, CSV, recording) [MB]; larger runs are refused")
      ->capture_default_str();
  c->add_option("--set", a->sets, "override a scalar key: --set beam.elements=16");
  c->callback([a, &exit_code] {
    auto* f = reinterpret_cast<int (*)(const ServeArgs*)>(draw_entry("slidelink serve", "slidelink_draw_serve"));
    exit_code = f ? f(a.get()) : io_error;
  });
}

}  // namespace slidelink::app
