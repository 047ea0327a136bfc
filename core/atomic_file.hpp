#pragma once
// A file that appears complete or not at all: written under a temporary name
// in the target's directory and renamed over the target on commit().

#include <cstdio>
#include <string>

namespace slidelink {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  // throws std::runtime_error if it cannot open
  ~AtomicFile();                          // removes the temporary unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* get() const { return f_; }
  const std::string& temp_path() const { return tmp_; }
  void commit();  // flush, close, rename; throws on failure

 private:
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  bool done_ = false;
};

}  // namespace slidelink
