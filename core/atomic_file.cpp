#include "core/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <csignal>
#include <unistd.h>

namespace slidelink {

namespace fs = std::filesystem;

namespace {

// The live temporaries, where a signal handler can reach them without
// allocating or locking: fixed slots, each free (0), being filled (1) or live (2).
// Constant-initialised, so the 64 KB stay untouched .bss until a temporary is
// claimed (a runtime initialiser faulted in 17 pages at every start-up:
// docs/performance-notes.md).
struct Slot {
  std::atomic<int> state{0};
  char path[1024]{};
};
constinit Slot g_slots[64];

Slot* claim(const std::string& path) {
  if (path.size() >= sizeof(Slot::path)) return nullptr;  // too long to track: removed only by the destructor
  for (Slot& s : g_slots) {
    int expected = 0;
    if (s.state.compare_exchange_strong(expected, 1)) {
      std::memcpy(s.path, path.c_str(), path.size() + 1);
      s.state.store(2);
      return &s;
    }
  }
  return nullptr;
}

extern "C" void on_signal(int sig) {
  for (Slot& s : g_slots)
    if (s.state.load() == 2) ::unlink(s.path);
  ::_exit(128 + sig);
}

}  // namespace

void remove_temporaries_on_signal() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
}

AtomicPath::AtomicPath(std::string final_path, const std::string& suffix) : final_(std::move(final_path)) {
  static std::atomic<unsigned> counter{0};  // several temporaries per process
  const fs::path p(final_);
  if (p.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(p.parent_path(), ec);
  }
  // Built by appends: GCC 12 warns falsely (-Wrestrict) on a chain of operator+.
  std::string name(".");
  name.append(p.filename().string()).append(".part").append(std::to_string(::getpid()));
  name.append("_").append(std::to_string(counter++)).append(suffix);
  temp_ = (p.parent_path() / name).string();
  slot_ = claim(temp_);
}

AtomicPath::~AtomicPath() {
  if (!committed_) std::remove(temp_.c_str());
  release();
}

void AtomicPath::release() {
  if (slot_) static_cast<Slot*>(slot_)->state.store(0);
  slot_ = nullptr;
}

void AtomicPath::commit() {
  if (std::rename(temp_.c_str(), final_.c_str()) != 0)
    throw std::runtime_error("cannot rename " + temp_ + " to " + final_ + ": " + std::strerror(errno));
  committed_ = true;
  release();
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  f_ = std::fopen(path_.temp().c_str(), "wb");
  if (!f_) throw std::runtime_error("cannot write " + path_.final_path() + ": " + std::strerror(errno));
}

AtomicFile::~AtomicFile() {
  if (f_) std::fclose(f_);
}

void AtomicFile::commit() {
  const bool ok = std::fflush(f_) == 0 && !std::ferror(f_);
  std::fclose(f_);
  f_ = nullptr;
  if (!ok) throw std::runtime_error("cannot write " + path_.final_path() + ": " + std::strerror(errno));
  path_.commit();
}

}  // namespace slidelink
