#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "render/frame_sink.hpp"
#include "render/png_io.hpp"

namespace slidelink::render {

namespace fs = std::filesystem;

// Workers that compress and write queued frames; a fixed set of row buffers
// (threads + 1), so no frame allocates once they exist.
struct PngSequenceSink::Pool {
  struct Job {
    long index;
    PngRows* rows;
  };
  std::vector<PngRows> buffers;
  std::vector<PngRows*> free;
  std::deque<Job> queue;
  std::vector<std::thread> workers;
  std::mutex mu;
  std::condition_variable cv;
  bool closing = false;
  int busy = 0;
  std::exception_ptr error;  // the first worker failure

  void work(const std::string& dir) {
    ByteBuffer bytes;
    std::unique_lock lk(mu);
    for (;;) {
      cv.wait(lk, [&] { return !queue.empty() || closing || error; });
      if (error || queue.empty()) return;
      const Job job = queue.front();
      queue.pop_front();
      ++busy;
      lk.unlock();
      std::exception_ptr failed;
      try {
        const std::size_t n = encode_png_rows(*job.rows, bytes);
        write_file_or_throw((fs::path(dir) / frame_name(job.index)).string(), bytes.data(), n);
      } catch (...) {
        failed = std::current_exception();
      }
      lk.lock();
      --busy;
      free.push_back(job.rows);
      if (failed && !error) error = failed;
      cv.notify_all();
    }
  }
};

PngSequenceSink::PngSequenceSink(std::string dir, int threads) : dir_(std::move(dir)), threads_(threads) {}

PngSequenceSink::~PngSequenceSink() {
  stop();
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
  if (pool_) return;
  int n = threads_ > 0 ? threads_ : static_cast<int>(std::thread::hardware_concurrency());
  n = std::clamp(n, 1, threads_ > 0 ? 64 : 4);
  pool_ = std::make_unique<Pool>();
  pool_->buffers.resize(static_cast<std::size_t>(n) + 1);
  for (PngRows& r : pool_->buffers) pool_->free.push_back(&r);
  for (int i = 0; i < n; ++i) pool_->workers.emplace_back([this] { pool_->work(dir_); });
}

void PngSequenceSink::write(const Image& frame) {
  if (!pool_) throw RenderError("PNG frames: write before open");
  Pool& p = *pool_;
  PngRows* rows = nullptr;
  {
    std::unique_lock lk(p.mu);
    p.cv.wait(lk, [&] { return !p.free.empty() || p.error; });
    if (p.error) std::rethrow_exception(p.error);
    rows = p.free.back();
    p.free.pop_back();
  }
  try {
    pack_png_rows(frame, *rows);
  } catch (...) {
    std::lock_guard lk(p.mu);
    p.free.push_back(rows);
    throw;
  }
  {
    std::lock_guard lk(p.mu);
    p.queue.push_back({next_++, rows});
  }
  p.cv.notify_all();
}

void PngSequenceSink::stop() {
  if (!pool_) return;
  {
    std::lock_guard lk(pool_->mu);
    pool_->closing = true;
  }
  pool_->cv.notify_all();
  for (std::thread& t : pool_->workers) t.join();
  pool_->workers.clear();
}

void PngSequenceSink::finish() {
  if (!pool_) throw RenderError("PNG frames: finish before open");
  stop();  // the workers write what is queued, then end
  if (pool_->error) std::rethrow_exception(pool_->error);
  finished_ = true;
}

}  // namespace slidelink::render
