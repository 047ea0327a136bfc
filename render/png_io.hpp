#pragma once
// PNG files. Written as 8-bit RGB with libdeflate (level 1, no row filter:
// docs/log/rendering-passes.md, "PNG frames"), read through libpng.

#include <cstdint>
#include <string>
#include <vector>

#include "render/image.hpp"

namespace slidelink::render {

// Writes `img` as 8-bit RGB (alpha is always opaque here) to a temporary name
// and renames it to `path`; on any failure no file is left and RenderError is thrown.
void write_png(const std::string& path, const Image& img);

// The same PNG in memory (slidelink serve's frames). Throws RenderError.
std::string encode_png(const Image& img);

// The same in steps, for writers that spread frames over threads
// (PngSequenceSink): the image's rows as deflate input (filter byte + RGB),
// then the file's bytes from them (the calling thread's compressor), then the
// file (a temporary renamed; RenderError on failure, nothing left).
struct PngRows {
  int width = 0, height = 0;
  ByteBuffer data;
};
void pack_png_rows(const Image& img, PngRows& rows);
// Returns the file's length: its bytes are buf[0, length). buf is grown, never
// shrunk, so a writer's buffer is not cleared again for every frame.
std::size_t encode_png_rows(const PngRows& rows, ByteBuffer& buf);
void write_file_or_throw(const std::string& path, const std::uint8_t* bytes, std::size_t n);

// Reads any 8-bit PNG into RGBA. Throws RenderError.
Image read_png(const std::string& path);

}  // namespace slidelink::render
