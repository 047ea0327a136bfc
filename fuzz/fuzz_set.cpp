// --set KEY=VALUE on a valid case: each input line is one override applied
// to fig04 (the paper's case), then the case is validated and compiled.
// Bytes -> Model or a LoadError, nothing else.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/load.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const nlohmann::json base = [] {
    std::ifstream in(SLIDELINK_SOURCE_DIR "/cases/fig04_deploy.json");
    return nlohmann::json::parse(in);
  }();
  std::vector<std::string> sets;
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  for (std::string line; std::getline(lines, line) && sets.size() < 16;) sets.push_back(line);
  nlohmann::json j = base;
  try {
    slidelink::apply_overrides(j, sets);
    const slidelink::Model m = slidelink::model_from_json(j, "fuzz");
    (void)m;
  } catch (const slidelink::LoadError&) {
  }
  return 0;
}
