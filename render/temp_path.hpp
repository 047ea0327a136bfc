#pragma once
// Output files appear complete or not at all: write to a temporary name in
// the target's directory (so the rename is atomic), rename on commit, remove
// the temporary otherwise.

#include <string>

namespace slidelink::render {

class TempPath {
 public:
  // `suffix` keeps an extension on the temporary (some writers look at it).
  explicit TempPath(std::string final_path, const std::string& suffix = ".tmp");
  ~TempPath();
  TempPath(const TempPath&) = delete;
  TempPath& operator=(const TempPath&) = delete;

  const std::string& temp() const { return temp_; }
  const std::string& final_path() const { return final_; }
  void commit();  // rename temp -> final; throws RenderError on failure

 private:
  std::string final_, temp_;
  bool committed_ = false;
};

}  // namespace slidelink::render
