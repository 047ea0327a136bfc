#pragma once
// PNG files through libpng. Writing uses the fast settings (zlib level 1, no
// row filter: docs/performance-notes.md).

#include <string>

#include "render/image.hpp"

namespace slidelink::render {

// Writes `img` as 8-bit RGB (alpha is always opaque here) to a temporary name
// and renames it to `path`; on any failure no file is left and RenderError is thrown.
void write_png(const std::string& path, const Image& img);

// The same PNG in memory (slidelink serve's frames). Throws RenderError.
std::string encode_png(const Image& img);

// Reads any 8-bit PNG into RGBA. Throws RenderError.
Image read_png(const std::string& path);

}  // namespace slidelink::render
