// Parameter studies (issue 17, docs/sweep.md): sweep, sweep-run, sweep-collect,
// and plot-sweep's command line. `sweep` expands and validates the sweep file,
// writes the plan (DIR/sweep.json, DIR/runs.txt, each run's case.json) and then
// either runs it with N worker processes of this executable (`sweep-run DIR
// --index I`) or writes the same command lines for GNU parallel or a Slurm
// array job. Every path ends in the same result files, and summary.csv is built
// from them alone (sweep-collect), so all three give the same summary.
#include <fcntl.h>
#include <signal.h>
#include <poll.h>
#include <spawn.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <climits>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <deque>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/sweep_args.hpp"
#include "core/atomic_file.hpp"
#include "core/convergence.hpp"
#include "core/csv.hpp"
#include "core/load.hpp"
#include "core/simulate.hpp"
#include "sweep/result.hpp"
#include "sweep/spec.hpp"

extern char** environ;

namespace slidelink::app {

// Named, so that a unity build's other commands' helpers (fail, WorkerArgs) do not clash.
namespace sweep_cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace slidelink::sweep;

// sweep and sweep-collect: some runs have no result (a worker could not write it).
constexpr int incomplete = 4;

struct SweepArgs {
  std::string spec, out, emit;
  std::vector<std::string> sets, sbatch;
  int jobs = 0;        // 0: one per core
  int chunk_size = 0;  // runs per command line (--emit); not given: 1 for parallel, 10 for slurm
  bool chunk_given = false;
  bool quiet = false, error_estimate = false;
};

struct WorkerArgs {
  std::string dir, index;
  bool quiet = false, error_estimate = false;
};

int fail(const char* cmd, const std::string& msg, int code) {
  std::fprintf(stderr, "%s: error: %s\n", cmd, msg.c_str());
  return code;
}

double cpu_now() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string host_name() {
  char h[256] = {};
  ::gethostname(h, sizeof h - 1);
  return h;
}

std::string self_exe() {
  char exe[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  return n > 0 ? std::string(exe, static_cast<size_t>(n)) : std::string("slidelink");
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string run_label(const Plan& p, const Run& r) {
  std::string s;
  for (std::size_t k = 0; k < p.axes.size() && k < r.values.size(); ++k)
    s += (k ? ", " : "") + p.axes[k].key + "=" + value_text(r.values[k]);
  return s;
}

// ---- sweep-run: one run in this process -------------------------------------

// Runs case `id` of DIR and writes trace.csv, then result.json. 0 when the
// result is recorded (the run may have failed numerically: that is a result),
// io_error when it could not be.
int run_one(const std::string& dir, const std::string& id, bool error_estimate, bool quiet) {
  const char* cmd = "slidelink sweep-run";
  const double cpu0 = cpu_now();
  const std::string rd = run_dir(dir, id);
  log_event(dir, "start " + id + " " + host_name() + " " + std::to_string(::getpid()));
  const std::string text = sweep::read_text(rd + "/case.json");
  const json j = json::parse(text, nullptr, false);
  if (text.empty() || j.is_discarded() || case_hash(j) != id)
    return fail(cmd, rd + "/case.json is missing or not the case of run " + id + " (rerun slidelink sweep to rewrite the plan)", io_error);
  Result res;
  res.id = id;
  res.host = host_name();
  std::optional<Model> m;
  try {
    m.emplace(model_from_json(j, "case"));
  } catch (const LoadError& e) {  // validated when planned: only a different build refuses it
    res.status = "failed", res.exit_code = bad_input, res.cause = e.what();
  }
  CsvTrace* trace_ptr = nullptr;
  std::optional<CsvTrace> trace;
  if (m) {
    trace.emplace(*m);
    trace_ptr = &*trace;
    Metrics& met = res.metrics;
    met.t_stop = motion_end(*m);
    const double EI = m->beam.EI;
    const RunResult r = simulate(*m, m->output_interval, [&](const Sample& s) {
      trace_ptr->add(s);
      met.add(s.t, s.tip_deflection, EI * s.exit_curvature, s.joints.torque1, s.joints.torque2, s.joints.slide_force);
    });
    met.finish();
    res.t_end = r.ok ? m->duration : r.t_end;
    res.steps = r.stats.steps, res.rejected = r.stats.rejected;
    if (!r.ok) {
      res.status = "failed", res.exit_code = numerical_failure, res.cause = r.failure;
      if (!quiet) std::fprintf(stderr, "%s: run %s: %s\n", cmd, id.c_str(), r.failure.c_str());
    } else {
      res.status = "ok";
      if (r.buckling_ratio > 1.0) {
        char w[160];
        std::snprintf(w, sizeof w, "warning: axial compression reached %.3g x the buckling load at t = %.6g s",
                      r.buckling_ratio, r.buckling_t);
        res.cause = w;
      }
      try {
        write_file_atomic(rd + "/trace.csv", trace->text());
      } catch (const std::exception& e) {
        return fail(cmd, e.what(), io_error);
      }
      res.trace_bytes = static_cast<long>(trace->text().size());
      if (error_estimate) {
        const ErrorEstimate e = estimate_errors(*m);
        Estimate est;
        if (e.ok) {
          est.time_max = e.time_max, est.time_rms = e.time_rms, est.space_max = e.space_max;
          est.space_rms = e.space_rms, est.space_order = e.space_order;
        } else {
          est.failure = e.failure;
        }
        res.estimate = est;
      }
    }
  }
  res.cpu_s = cpu_now() - cpu0;
  try {
    write_file_atomic(rd + "/result.json", to_json(res).dump(1) + "\n");
  } catch (const std::exception& e) {
    return fail(cmd, e.what(), io_error);
  }
  char end[96];
  std::snprintf(end, sizeof end, " %s %.6f", res.status.c_str(), res.cpu_s);
  log_event(dir, "end " + id + end);
  return ok;
}

// Whether run `id` is done for a rerun: complete, and not a worker's crash (a
// crash may have been the machine's, an OOM kill: a rerun tries it again).
bool done_before(const std::string& dir, const std::string& id, bool estimate) {
  const std::optional<Result> r = complete_result(dir, id, estimate);
  return r && r->status != "crashed";
}

// "7" or "3-9" (inclusive), within [0, n).
bool parse_range(const std::string& s, long n, long& a, long& b) {
  char* end = nullptr;
  a = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str()) return false;
  b = a;
  if (*end == '-') {
    const char* p = end + 1;
    b = std::strtol(p, &end, 10);
    if (end == p) return false;
  }
  return *end == 0 && a >= 0 && a <= b && b < n;
}

int cmd_sweep_run(const WorkerArgs& a) {
  const char* cmd = "slidelink sweep-run";
  std::vector<std::string> ids;
  try {
    ids = read_index(a.dir);
  } catch (const LoadError& e) {
    return fail(cmd, e.what(), bad_input);
  }
  const long n = static_cast<long>(ids.size());
  if (a.index == "-") {
    // The local driver's worker: run indices arrive on stdin, one a line; each
    // is answered on stdout ("I CODE") when its files are written. One process
    // serves many runs, so the start-up is paid once per worker, not per run.
    std::signal(SIGPIPE, SIG_IGN);
    char line[64];
    while (std::fgets(line, sizeof line, stdin)) {
      char* end = nullptr;
      const long i = std::strtol(line, &end, 10);
      if (end == line || i < 0 || i >= n) return fail(cmd, std::string("bad index from the driver: ") + line, bad_input);
      const std::string& id = ids[static_cast<std::size_t>(i)];
      const int c = done_before(a.dir, id, a.error_estimate) ? ok : run_one(a.dir, id, a.error_estimate, a.quiet);
      std::fprintf(stdout, "%ld %d\n", i, c);
      std::fflush(stdout);
    }
    return ok;
  }
  long first = 0, last = 0;
  if (!parse_range(a.index, n, first, last))
    return fail(cmd, "--index '" + a.index + "': expected I or I-J within 0-" + std::to_string(n - 1), bad_input);
  int code = ok;
  for (long i = first; i <= last; ++i) {
    const std::string& id = ids[static_cast<std::size_t>(i)];
    if (done_before(a.dir, id, a.error_estimate)) continue;  // resumed: done before
    const int c = run_one(a.dir, id, a.error_estimate, a.quiet);
    if (c != ok) code = c;
  }
  return code;
}

// ---- sweep: the local driver -------------------------------------------------

// The signals the driver waits for: its children's ends and the requests to stop.
sigset_t driver_signals() {
  sigset_t s;
  sigemptyset(&s);
  for (int sig : {SIGCHLD, SIGINT, SIGTERM, SIGHUP, SIGPIPE}) sigaddset(&s, sig);
  return s;
}

// A stop request already pending (the driver blocks them while it writes).
int pending_stop() {
  sigset_t p;
  sigpending(&p);
  for (int sig : {SIGINT, SIGTERM, SIGHUP})
    if (sigismember(&p, sig)) return sig;
  return 0;
}

// A worker process: `slidelink sweep-run DIR --index -`, fed run indices on a pipe.
struct Worker {
  pid_t pid = -1;
  int to = -1, from = -1;  // its stdin (we write indices), its stdout (it answers)
  std::deque<long> runs;   // plan indices sent, in order: the first is running, the next queued in its pipe
  std::string buf;         // a partial answer line
};

bool spawn_worker(const std::string& exe, const std::string& dir, bool estimate, Worker& w) {
  int in[2], out[2];
  if (::pipe2(in, O_CLOEXEC) != 0) return false;
  if (::pipe2(out, O_CLOEXEC) != 0) {
    ::close(in[0]), ::close(in[1]);
    return false;
  }
  std::vector<std::string> args{"slidelink", "sweep-run", dir, "--index", "-", "-q"};
  if (estimate) args.push_back("--error-estimate");
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, def = driver_signals();
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &def);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &fa, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  ::close(in[0]), ::close(out[1]);
  if (rc != 0) {
    ::close(in[1]), ::close(out[0]);
    errno = rc;
    return false;
  }
  w = Worker{};
  w.pid = pid, w.to = in[1], w.from = out[0];
  return true;
}

int emit(const SweepArgs& a, const Plan& plan, const std::string& dir) {
  const char* cmd = "slidelink sweep";
  const std::string exe = shell_quote(self_exe());
  const std::string qdir = shell_quote(dir);
  const long n = static_cast<long>(plan.runs.size());
  const std::string flags = std::string(" -q") + (plan.error_estimate ? " --error-estimate" : "");
  if (a.emit == "parallel") {
    const long c = a.chunk_size > 0 ? a.chunk_size : 1;
    std::string lines;
    for (long i = 0; i < n; i += c) {
      const long j = std::min(n - 1, i + c - 1);
      lines += exe + " sweep-run " + qdir + " --index " + std::to_string(i) + (j > i ? "-" + std::to_string(j) : "") + flags + "\n";
    }
    write_file_atomic(dir + "/parallel.txt", lines);
    std::fprintf(stderr, "%s: %ld runs, %ld command lines -> %s/parallel.txt\n  parallel --will-cite --jobs N < %s/parallel.txt && %s sweep-collect %s\n",
                 cmd, n, (n + c - 1) / c, dir.c_str(), qdir.c_str(), exe.c_str(), qdir.c_str());
    return ok;
  }
  const long c = a.chunk_size > 0 ? a.chunk_size : 10;
  const long tasks = (n + c - 1) / c;
  std::string s = "#!/bin/bash\n# slidelink sweep --emit slurm (docs/sweep.md): " + plan.name + ", " + std::to_string(n) +
                  " runs in " + std::to_string(tasks) + " array tasks of " + std::to_string(c) + ".\n"
                  "# Submit: sbatch " + qdir + "/sweep.sbatch   then: " + exe + " sweep-collect " + qdir + "\n"
                  "# Resubmitting reruns only the runs without complete outputs.\n";
  s += "#SBATCH --job-name=sweep-" + plan.name + "\n#SBATCH --array=0-" + std::to_string(tasks - 1) + "\n";
  s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n#SBATCH --output=" + dir + "/slurm/%A_%a.out\n";
  for (const std::string& o : a.sbatch) s += "#SBATCH " + o + "\n";
  s += "set -eu\nfirst=$(( SLURM_ARRAY_TASK_ID * " + std::to_string(c) + " ))\nlast=$(( first + " + std::to_string(c - 1) +
       " ))\nif [ \"$last\" -ge " + std::to_string(n) + " ]; then last=" + std::to_string(n - 1) + "; fi\n";
  s += "exec " + exe + " sweep-run " + qdir + " --index \"$first-$last\"" + flags + "\n";
  fs::create_directories(dir + "/slurm");  // sbatch does not create the output folder
  write_file_atomic(dir + "/sweep.sbatch", s);
  ::chmod((dir + "/sweep.sbatch").c_str(), 0755);
  std::fprintf(stderr, "%s: %ld runs, %ld array tasks -> %s/sweep.sbatch\n  sbatch --wait %s/sweep.sbatch && %s sweep-collect %s\n",
               cmd, n, tasks, dir.c_str(), qdir.c_str(), exe.c_str(), qdir.c_str());
  if (tasks > 1001)
    std::fprintf(stderr, "%s: warning: %ld array tasks is more than Slurm's default MaxArraySize (1001): raise --chunk-size if sbatch refuses it\n",
                 cmd, tasks);
  return ok;
}

int cmd_sweep(const SweepArgs& a) {
  const char* cmd = "slidelink sweep";
  // Stop requests and children's ends are waited for (signalfd), never handled
  // asynchronously: a file being written is finished first, a stop kills the
  // workers (whose own handlers remove their temporaries) and waits for them.
  const sigset_t sigs = driver_signals();
  ::sigprocmask(SIG_BLOCK, &sigs, nullptr);
  if (a.emit != "" && a.emit != "parallel" && a.emit != "slurm")
    return fail(cmd, "--emit '" + a.emit + "': expected parallel or slurm", bad_input);
  if (a.jobs < 0 || a.jobs > 1024) return fail(cmd, "--jobs must be in [1, 1024] (0: one per core)", bad_input);
  if (a.chunk_size < 0 || (a.chunk_size == 0 && a.chunk_given))
    return fail(cmd, "--chunk-size " + std::to_string(a.chunk_size) + ": must be at least 1 (runs per command line or array task)",
                bad_input);
  const auto t0 = std::chrono::steady_clock::now();
  Plan plan;
  try {
    plan = load_plan(a.spec, a.sets);
  } catch (const LoadError& e) {
    return fail(cmd, std::string(e.what()) + " (nothing run, nothing written)", bad_input);
  }
  if (a.error_estimate) plan.error_estimate = true;
  std::string dir = a.out.empty() ? "out/" + fs::path(a.spec).stem().string() : a.out;
  std::error_code ec;
  const fs::path abs = fs::absolute(dir, ec);
  if (!ec) dir = abs.lexically_normal().string();
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  // One driver per folder, and the lock taken before anything is written:
  // a second (or --emit beside a running one) would replace runs.txt,
  // sweep.json and the case files under the running sweep.
  fs::create_directories(dir, ec);
  const int lock = ::open((dir + "/sweep.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock < 0) return fail(cmd, "cannot create " + dir + "/sweep.lock: " + std::strerror(errno), io_error);
  if (::flock(lock, LOCK_EX | LOCK_NB) != 0)
    return fail(cmd, "another slidelink sweep is running in " + dir + " (" + dir + "/sweep.lock is locked; nothing written)",
                io_error);
  try {
    write_plan(dir, plan);
    if (a.emit != "") return emit(a, plan, dir);
  } catch (const std::exception& e) {
    return fail(cmd, e.what(), io_error);
  }
  const int jobs = a.jobs > 0 ? a.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < plan.runs.size(); ++i)
    if (!done_before(dir, plan.runs[i].id, plan.error_estimate)) todo.push_back(i);
  const std::size_t reused = plan.runs.size() - todo.size();
  Progress progress("sweep", "runs", static_cast<double>(plan.runs.size()), a.quiet);
  const std::string exe = self_exe();
  const int sfd = ::signalfd(-1, &sigs, SFD_CLOEXEC | SFD_NONBLOCK);
  if (sfd < 0) return fail(cmd, std::string("signalfd: ") + std::strerror(errno), io_error);
  std::vector<Worker> workers;
  std::size_t next = 0, done = 0;
  int failed = 0, spawn_failures = 0;
  int stop = pending_stop();
  double child_cpu = 0.0;
  auto note = [&](const std::string& line) {  // a line above the progress bar
    if (progress.shown()) std::fputs("\r\033[K", stderr);
    std::fprintf(stderr, "%s: %s\n", cmd, line.c_str());
  };
  auto label = [&](long i) {
    const Run& run = plan.runs[static_cast<std::size_t>(i)];
    return "run " + std::to_string(run.index) + " (" + run_label(plan, run) + ")";
  };
  // A run's end as the worker answered it, or as its death left it.
  auto finished = [&](long i, bool answered, int status) {
    const Run& run = plan.runs[static_cast<std::size_t>(i)];
    const std::optional<Result> r = complete_result(dir, run.id, plan.error_estimate);
    if (stop && !r) return;  // stopped by us before it finished: not a result
    ++done;
    if (r) {
      if (r->status != "ok") ++failed, note(label(i) + ": " + r->status + ": " + r->cause);
    } else if (!answered && WIFSIGNALED(status)) {  // the worker died on it: recorded (a rerun tries it again)
      Result c;
      c.id = run.id, c.status = "crashed", c.exit_code = 128 + WTERMSIG(status), c.host = host_name();
      c.cause = "the worker was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
      try {
        write_file_atomic(run_dir(dir, run.id) + "/result.json", to_json(c).dump(1) + "\n");
      } catch (const std::exception&) {
      }
      ++failed, note(label(i) + ": " + c.cause);
    } else {
      note(label(i) + ": no result (see the message above)");
    }
  };
  // Keeps kQueued runs sent to worker w, so that it starts the next one without
  // waiting for this driver to be scheduled (on a busy machine that wait was a
  // few ms per run); closes its input when nothing is left (it then exits).
  constexpr std::size_t kQueued = 2;
  std::vector<long> requeue;  // runs sent to a worker that died before starting them
  auto more = [&] { return !stop && (!requeue.empty() || next < todo.size()); };
  auto feed = [&](Worker& w) {
    while (w.to >= 0 && w.runs.size() < kQueued && more()) {
      long i;
      if (!requeue.empty()) {
        i = requeue.back();
        requeue.pop_back();
      } else {
        i = static_cast<long>(todo[next++]);
      }
      w.runs.push_back(i);
      const std::string line = std::to_string(i) + "\n";
      if (::write(w.to, line.data(), line.size()) != static_cast<ssize_t>(line.size()))
        ::close(w.to), w.to = -1;  // it died: its end is reaped below, its runs with it
    }
    if (w.runs.empty() && w.to >= 0) ::close(w.to), w.to = -1;
  };
  auto start_workers = [&] {
    while (static_cast<int>(workers.size()) < jobs && more() && spawn_failures < 3) {
      Worker w;
      if (!spawn_worker(exe, dir, plan.error_estimate, w)) {
        ++spawn_failures;
        note(std::string("could not start a worker: ") + std::strerror(errno));
        continue;
      }
      workers.push_back(w);
      feed(workers.back());
    }
  };
  start_workers();
  while (!workers.empty()) {
    std::vector<pollfd> fds{{sfd, POLLIN, 0}};
    for (const Worker& w : workers) fds.push_back({w.from, static_cast<short>(w.from >= 0 ? POLLIN : 0), 0});
    const int np = ::poll(fds.data(), fds.size(), 100);
    if (np > 0 && (fds[0].revents & POLLIN)) {
      signalfd_siginfo si{};
      while (::read(sfd, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
        const int sig = static_cast<int>(si.ssi_signo);
        if ((sig == SIGINT || sig == SIGTERM || sig == SIGHUP) && !stop) {
          stop = sig;
          for (Worker& w : workers) {
            ::kill(w.pid, SIGTERM);
            if (w.to >= 0) ::close(w.to), w.to = -1;
          }
        }
      }
    }
    for (std::size_t k = 0; k < workers.size(); ++k) {
      Worker& w = workers[k];
      if (w.from < 0 || !(fds[k + 1].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char b[256];
      const ssize_t got = ::read(w.from, b, sizeof b);
      if (got <= 0) {  // its end: reaped below
        ::close(w.from), w.from = -1;
        continue;
      }
      w.buf.append(b, static_cast<std::size_t>(got));
      for (std::size_t nl; (nl = w.buf.find('\n')) != std::string::npos;) {
        const std::string line = w.buf.substr(0, nl);
        w.buf.erase(0, nl + 1);
        if (!w.runs.empty() && std::strtol(line.c_str(), nullptr, 10) == w.runs.front()) {
          const long i = w.runs.front();
          w.runs.pop_front();
          finished(i, true, 0);
          feed(w);
        }
      }
    }
    // Workers that ended: a crash mid-run is that run's result; a replacement carries on.
    int status = 0;
    rusage ru{};
    for (pid_t pid; (pid = ::wait4(-1, &status, WNOHANG, &ru)) > 0;) {
      child_cpu += static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                   1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
      for (std::size_t k = 0; k < workers.size(); ++k) {
        if (workers[k].pid != pid) continue;
        Worker w = workers[k];
        workers.erase(workers.begin() + static_cast<long>(k));
        if (w.to >= 0) ::close(w.to);
        if (w.from >= 0) ::close(w.from);
        if (!w.runs.empty()) {  // it died on the first; the others it never started
          finished(w.runs.front(), false, status);
          for (std::size_t q = w.runs.size(); q-- > 1;)
            if (!complete_result(dir, plan.runs[static_cast<std::size_t>(w.runs[q])].id, plan.error_estimate)) requeue.push_back(w.runs[q]);
        }
        break;
      }
    }
    start_workers();
    const std::string detail = std::to_string(failed) + " failed";
    progress.update(static_cast<double>(reused + done),
                    todo.empty() ? 1.0 : static_cast<double>(done) / static_cast<double>(todo.size()), detail);
  }
  ::close(sfd);
  progress.finish();
  const double driver_cpu = cpu_now();  // the whole process: planning, validation, the case files, the loop
  if (stop) {
    std::fprintf(stderr, "%s: stopped by %s after %zu of %zu runs (%zu done now); nothing half-written: the same command finishes the rest\n",
                 cmd, strsignal(stop), reused + done, plan.runs.size(), done);
    return 128 + stop;
  }
  Summary s = build_summary(dir, plan);
  try {
    write_file_atomic(summary_path(dir), s.csv);
  } catch (const std::exception& e) {
    return fail(cmd, e.what(), io_error);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) {
    double runs_cpu = 0.0;  // the runs' own CPU time (the summary's cpu_s) of the runs done now
    for (std::size_t k = 0; k < todo.size(); ++k)
      if (const std::optional<Result> r = complete_result(dir, plan.runs[todo[k]].id, plan.error_estimate))
        runs_cpu += std::isfinite(r->cpu_s) ? r->cpu_s : 0.0;
    std::fprintf(stderr, "%s: %zu runs (%zu now, %zu done before): %d ok, %d failed, %d missing -> %s (%.2f s, %d jobs)\n",
                 cmd, plan.runs.size(), done, reused, s.ok, s.failed, s.missing, summary_path(dir).c_str(), wall, jobs);
    if (done > 0)
      std::fprintf(stderr, "%s: CPU: runs %.3f s, their worker processes %.3f s, this driver %.3f s: %.3f ms per run outside the runs\n",
                   cmd, runs_cpu, child_cpu, driver_cpu, 1e3 * (child_cpu + driver_cpu - runs_cpu) / static_cast<double>(done));
  }
  return s.missing > 0 ? incomplete : s.failed > 0 ? numerical_failure : ok;
}

int cmd_sweep_collect(const std::string& dir_arg, bool quiet) {
  const char* cmd = "slidelink sweep-collect";
  std::string dir = dir_arg;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  Plan plan;
  try {
    plan = read_plan(dir);
  } catch (const LoadError& e) {
    return fail(cmd, e.what(), bad_input);
  }
  Summary s = build_summary(dir, plan);
  try {
    write_file_atomic(summary_path(dir), s.csv);
  } catch (const std::exception& e) {
    return fail(cmd, e.what(), io_error);
  }
  // Failed and missing runs are always reported: they are what the command is for.
  const std::size_t shown = std::min<std::size_t>(s.problems.size(), 20);
  for (std::size_t i = 0; i < shown; ++i) std::fprintf(stderr, "%s: %s\n", cmd, s.problems[i].c_str());
  if (s.problems.size() > shown) std::fprintf(stderr, "%s: ... and %zu more\n", cmd, s.problems.size() - shown);
  if (!quiet || s.failed || s.missing)
    std::fprintf(stderr, "%s: %zu runs: %d ok, %d failed, %d missing -> %s\n", cmd, plan.runs.size(), s.ok, s.failed,
                 s.missing, summary_path(dir).c_str());
  return s.missing > 0 ? incomplete : s.failed > 0 ? numerical_failure : ok;
}

}  // namespace
}  // namespace sweep_cli

void register_sweep_commands(CLI::App& app, int& exit_code) {
  using namespace sweep_cli;
  auto a = std::make_shared<SweepArgs>();
  CLI::App* s = app.add_subcommand(
      "sweep", "a parameter study: a sweep file's runs on this machine (--jobs N), or command lines for GNU "
               "parallel or a Slurm array job (--emit); DIR/summary.csv, one row per run (docs/sweep.md)");
  s->add_option("spec", a->spec, "sweep file (JSON): base case and axes")->required();
  s->add_option("--out", a->out, "output folder (default out/<sweep file's name>); rerun to resume");
  s->add_option("--jobs,-j", a->jobs, "worker processes (default: one per core)");
  s->add_option("--set", a->sets,
                "override a key: of the base case (beam.elements=8, or base.KEY), or of the sweep file "
                "(combine, error_estimate, axes.I.values=[...], axes.I.count=...)")
      ->take_all();
  s->add_flag("--error-estimate", a->error_estimate, "each run's error estimate as well (re-runs it, ~8x the cost)");
  s->add_option("--emit", a->emit, "write command lines instead of running: parallel (DIR/parallel.txt) or slurm (DIR/sweep.sbatch)");
  CLI::Option* chunk =
      s->add_option("--chunk-size", a->chunk_size, "runs per command line or array task, at least 1 (default 1 for parallel, 10 for slurm)");
  s->add_option("--sbatch", a->sbatch, "an #SBATCH line for --emit slurm: --sbatch=--partition=short --sbatch=--time=10")->take_all();
  s->add_flag("-q,--quiet", a->quiet, "no progress or summary line on stderr");
  s->callback([a, chunk, &exit_code] {
    a->chunk_given = chunk->count() > 0;
    exit_code = cmd_sweep(*a);
  });

  auto r = std::make_shared<WorkerArgs>();
  CLI::App* w = app.add_subcommand("sweep-run", "runs I..J of a planned sweep (what sweep's workers, GNU parallel lines and Slurm tasks call)");
  w->group("");  // hidden: an interface between slidelink processes
  w->add_option("dir", r->dir, "sweep folder")->required();
  w->add_option("--index", r->index, "run I or runs I-J (0-based, inclusive); - : indices on stdin, answered on stdout (sweep's workers)")->required();
  w->add_flag("--error-estimate", r->error_estimate, "each run's error estimate as well");
  w->add_flag("-q,--quiet", r->quiet, "failures only in result.json");
  w->callback([r, &exit_code] {
    std::string& d = r->dir;
    while (d.size() > 1 && d.back() == '/') d.pop_back();
    exit_code = cmd_sweep_run(*r);
  });

  auto c = std::make_shared<WorkerArgs>();
  CLI::App* cc = app.add_subcommand("sweep-collect", "DIR/summary.csv from the runs that finished; reports failed and missing runs");
  cc->add_option("dir", c->dir, "sweep folder")->required();
  cc->add_flag("-q,--quiet", c->quiet, "no summary line when every run is complete");
  cc->callback([c, &exit_code] { exit_code = cmd_sweep_collect(c->dir, c->quiet); });

#ifdef SLIDELINK_HAVE_RENDER
  auto p = std::make_shared<PlotSweepArgs>();
  CLI::App* pc = app.add_subcommand("plot-sweep", "a summary column against one axis, a line per value of another, as PNG");
  pc->add_option("dir", p->dir, "sweep folder (with summary.csv)")->required();
  pc->add_option("--x", p->x, "axis key on x, e.g. joints.slide.rate")->required();
  pc->add_option("--y", p->y, "summary column on y, e.g. peak_abs_tip_m")->required();
  pc->add_option("--group", p->group, "axis key: one line per value");
  pc->add_option("--where", p->where, "KEY=VALUE: only runs with this axis value (for the axes not on x or group)")->take_all();
  pc->add_option("--png", p->png, "output PNG (default DIR/<y>_vs_<x>.png)");
  pc->add_option("--size", p->size, "image size WxH")->capture_default_str();
  pc->add_option("--title", p->title, "title (default: the sweep's description or name)");
  pc->add_flag("--log-x", p->log_x, "decade x axis");
  pc->add_flag("--log-y", p->log_y, "decade y axis");
  pc->callback([p, &exit_code] {
    auto* f = reinterpret_cast<int (*)(const PlotSweepArgs*)>(draw_entry("slidelink plot-sweep", "slidelink_draw_plot_sweep"));
    exit_code = f ? f(p.get()) : io_error;
  });
#endif
}

}  // namespace slidelink::app
