#pragma once
// Render's writers use core's AtomicPath (temporary name in the target's
// directory, rename on commit); this reports a failed rename as a RenderError
// like every other render failure.

#include "core/atomic_file.hpp"
#include "render/image.hpp"

namespace slidelink::render {

inline void commit_or_throw(AtomicPath& p) {
  try {
    p.commit();
  } catch (const std::runtime_error& e) {
    throw RenderError(e.what());
  }
}

}  // namespace slidelink::render
