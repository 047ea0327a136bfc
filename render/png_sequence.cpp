#include "render/frame_sink.hpp"

#include <cstdio>
#include <filesystem>

#include "render/png_io.hpp"

namespace slidelink::render {

namespace fs = std::filesystem;

PngSequenceSink::PngSequenceSink(std::string dir) : dir_(std::move(dir)) {}

PngSequenceSink::~PngSequenceSink() {
  if (finished_) return;
  for (long k = 0; k < next_; ++k) {
    std::error_code ec;
    fs::remove(fs::path(dir_) / frame_name(k), ec);
  }
}

std::string PngSequenceSink::frame_name(long index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%06ld.png", index);
  return buf;
}

void PngSequenceSink::open(int, int, int) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) throw RenderError("cannot create directory " + dir_ + ": " + ec.message());
}

void PngSequenceSink::write(const Image& frame) {
  write_png((fs::path(dir_) / frame_name(next_)).string(), frame);
  ++next_;
}

void PngSequenceSink::finish() { finished_ = true; }

}  // namespace slidelink::render
