#include "core/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <unistd.h>

namespace slidelink {

namespace fs = std::filesystem;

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
}

AtomicPath::~AtomicPath() {
  if (!committed_) std::remove(temp_.c_str());
}

void AtomicPath::commit() {
  if (std::rename(temp_.c_str(), final_.c_str()) != 0)
    throw std::runtime_error("cannot rename " + temp_ + " to " + final_ + ": " + std::strerror(errno));
  committed_ = true;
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
