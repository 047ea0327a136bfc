#pragma once
// CSV traces (docs/case-format.md): t, free_length, tip_deflection first, then
// the recommended columns. Rows are collected in memory and written at once,
// so a failed run leaves no partial file.

#include <string>

#include "core/simulate.hpp"

namespace slidelink {

class CsvTrace {
 public:
  explicit CsvTrace(const Model& m);
  void add(const Sample& s);           // one row
  const std::string& text() const { return text_; }
  long rows() const { return rows_; }
  static const char* header();

 private:
  const Model& m_;
  std::string text_;
  long rows_ = 0;
};

// Writes text to path atomically ("-" = stdout). Throws std::runtime_error.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace slidelink
