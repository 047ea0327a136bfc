#include "serve/codec.hpp"

#include <turbojpeg.h>

#include "render/png_io.hpp"

namespace slidelink::serve {

FrameEncoder::FrameEncoder(FrameCodec codec, int jpeg_quality) : codec_(codec), quality_(jpeg_quality) {
  if (quality_ < 1 || quality_ > 100) throw render::RenderError("JPEG quality must be in [1, 100]");
  if (codec_ == FrameCodec::jpeg) {
    tj_ = tjInitCompress();
    if (!tj_) throw render::RenderError(std::string("libturbojpeg: ") + tjGetErrorStr());
  }
}

FrameEncoder::~FrameEncoder() {
  if (tj_) tjDestroy(tj_);
}

void FrameEncoder::encode(const render::Image& img, std::string& out) {
  if (codec_ == FrameCodec::png) {
    out = render::encode_png(img);
    return;
  }
  // 4:2:0 with the fast DCT: a third less time than 4:4:4 at 720p; the
  // panel's text stays legible at quality 85 (docs/serve.md).
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  if (tjCompress2(tj_, img.rgba.data(), img.width, 0, img.height, TJPF_RGBX, &buf, &size, TJSAMP_420, quality_,
                  TJFLAG_FASTDCT) != 0) {
    const std::string err = tjGetErrorStr2(tj_);
    tjFree(buf);
    throw render::RenderError("libturbojpeg: " + err);
  }
  out.assign(reinterpret_cast<const char*>(buf), size);
  tjFree(buf);
}

}  // namespace slidelink::serve
