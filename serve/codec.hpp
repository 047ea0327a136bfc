#pragma once
// How frames travel to the browser: JPEG through libturbojpeg (the default,
// chosen by measurement: docs/serve.md) or PNG (lossless, slower to encode).

#include <string>

#include "render/image.hpp"

namespace slidelink::serve {

enum class FrameCodec { jpeg, png };

class FrameEncoder {
 public:
  FrameEncoder(FrameCodec codec, int jpeg_quality);  // quality 1..100; throws render::RenderError
  ~FrameEncoder();
  FrameEncoder(const FrameEncoder&) = delete;
  FrameEncoder& operator=(const FrameEncoder&) = delete;

  // The RGB of `img` (alpha ignored), compressed, into `out`.
  void encode(const render::Image& img, std::string& out);
  const char* mime() const { return codec_ == FrameCodec::jpeg ? "image/jpeg" : "image/png"; }

 private:
  FrameCodec codec_;
  int quality_;
  void* tj_ = nullptr;  // tjhandle
};

}  // namespace slidelink::serve
