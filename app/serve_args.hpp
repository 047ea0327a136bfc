#pragma once
// Arguments of `slidelink serve`, shared by its command line (app/cmd_serve.cpp,
// in the executable) and the server (serve/server.cpp, in the render module).

#include <string>
#include <vector>

namespace slidelink::app {

struct ServeArgs {
  std::string case_path;
  std::vector<std::string> sets;
  int port = 0;  // 0: any free port
  std::string bind = "127.0.0.1";
  std::string out = "out/serve";
  std::string frames = "jpeg";  // jpeg | png
  int quality = 85;             // JPEG
  std::string deltas = "on";    // on | off: changed tiles between frames (docs/serve.md)
  double request_timeout = 10;  // [s] for a request's headers and body to arrive
  int max_client_connections = 32;  // open at once from one client address (all of loopback is one)
  double max_run_mb = 64;       // what one run may hold for playback, its CSV and recording [MB]
};

}  // namespace slidelink::app
