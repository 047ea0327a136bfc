#include "render/temp_path.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "render/image.hpp"

namespace slidelink::render {

namespace fs = std::filesystem;

TempPath::TempPath(std::string final_path, const std::string& suffix) : final_(std::move(final_path)) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(final_);
  // Built by appends: GCC 12 warns falsely (-Wrestrict) on a chain of operator+.
  std::string name(".");
  name.append(p.filename().string()).append(".part").append(std::to_string(::getpid()));
  name.append("_").append(std::to_string(counter++)).append(suffix);
  temp_ = (p.parent_path() / name).string();
  // Like the CSV writer: the target's directory is created when missing.
  if (p.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(p.parent_path(), ec);
  }
}

TempPath::~TempPath() {
  if (!committed_) std::remove(temp_.c_str());
}

void TempPath::commit() {
  if (std::rename(temp_.c_str(), final_.c_str()) != 0)
    throw RenderError("cannot rename " + temp_ + " to " + final_ + ": " + std::strerror(errno));
  committed_ = true;
}

}  // namespace slidelink::render
