#pragma once
// Files that appear complete or not at all: written under a temporary name in
// the target's directory (created when missing), renamed over the target on
// commit(), removed otherwise.

#include <cstdio>
#include <string>

namespace slidelink {

// The temporary name and its fate, for writers that open the file themselves
// (libpng, the MP4 writer). `suffix` keeps an extension some writers look at.
class AtomicPath {
 public:
  explicit AtomicPath(std::string final_path, const std::string& suffix = ".tmp");
  ~AtomicPath();  // removes the temporary unless committed
  AtomicPath(const AtomicPath&) = delete;
  AtomicPath& operator=(const AtomicPath&) = delete;

  const std::string& temp() const { return temp_; }
  const std::string& final_path() const { return final_; }
  void commit();  // rename temp -> final; throws std::runtime_error

 private:
  void release();  // stops tracking the temporary for the signal handler

  std::string final_, temp_;
  bool committed_ = false;
  void* slot_ = nullptr;  // where remove_temporaries_on_signal() finds the temporary
};

// An AtomicPath opened as a stdio stream.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  // throws std::runtime_error if it cannot open
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* get() const { return f_; }
  const std::string& temp_path() const { return path_.temp(); }
  void commit();  // flush, close, rename; throws on failure

 private:
  AtomicPath path_;
  std::FILE* f_ = nullptr;
};

// SIGINT, SIGTERM and SIGHUP end the process with 128 + the signal's number
// after removing every temporary an AtomicPath holds, so an interrupted run,
// render or sweep leaves no half-written file and earlier outputs untouched.
// Called once by the executable at start-up.
void remove_temporaries_on_signal();

}  // namespace slidelink
