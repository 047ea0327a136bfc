// The command line as a whole: each input line is one argument. Whatever the
// arguments, the exit status is one of the documented ones (0, 1, 2, 3) and a
// command that fails writes nothing. Runs happen in a scratch directory and
// are kept short (solver.max_steps, duration appended to run and info), so
// that the fuzzer explores the command line, not long simulations; the
// loader itself is fuzz_load's and fuzz_set's.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.hpp"

namespace fs = std::filesystem;

namespace {
std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (!e.is_directory()) out.push_back(e.path());
  return out;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fs::path scratch = [] {
    char tmpl[] = "/tmp/slidelink_fuzz_cli_XXXXXX";
    const fs::path p = ::mkdtemp(tmpl);
    fs::current_path(p);
    std::freopen("/dev/null", "w", stdout);  // help texts and CSV on "-"
    return p;
  }();
  std::vector<std::string> args = {"slidelink"};
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  // "@" at the start of an argument stands for the source tree ("@cases/fig04_deploy.json").
  for (std::string a; std::getline(lines, a) && args.size() < 16;)
    args.push_back(a.rfind('@', 0) == 0 ? SLIDELINK_SOURCE_DIR "/" + a.substr(1) : a);
  if (args.size() > 1) {
    const std::string& cmd = args[1];
    // Long by design (many runs) or not built here: left to their own tests.
    if (cmd == "converge" || cmd == "estimate" || cmd == "render" || cmd == "plot" || cmd == "contact-sheet")
      return 0;
    // Sweeps start worker processes of the executable (here the fuzzer itself)
    // and have their own tests (tests/sweep).
    if (cmd.find("sweep") != std::string::npos) return 0;
    if (cmd == "run" || cmd == "info")
      args.insert(args.end(), {"--set", "solver.max_steps=2000", "--set", "duration=0.05"});
  }
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int rc = slidelink::app::run_cli(static_cast<int>(args.size()), argv.data());
  if (rc < 0 || rc > 3) std::abort();                        // undocumented exit status
  if (rc != 0 && !files_in(scratch).empty()) std::abort();   // a failed command wrote something
  for (const fs::path& f : files_in(scratch)) fs::remove(f);
  return 0;
}
