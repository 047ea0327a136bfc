// Case loader: bytes -> Model or a LoadError, nothing else. JSON that does
// not parse is the loader's "malformed JSON" path (core/load.cpp).
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "core/load.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(data, data + size);
  } catch (const nlohmann::json::exception&) {
    return 0;
  }
  try {
    const slidelink::Model m = slidelink::model_from_json(j, "fuzz");
    (void)m;
  } catch (const slidelink::LoadError&) {
  }
  return 0;
}
