// H.264/MP4 writer: libx264 itself, opened with dlopen, and render/mp4_file's
// container (libavformat's would load ~110 libraries: docs/performance.md,
// "Third pass", start-up).
#include <dlfcn.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <thread>

extern "C" {
#include <x264.h>
}

#include "render/frame_sink.hpp"
#include "render/mp4_file.hpp"
#include "render/temp_path.hpp"
#include "render/yuv.hpp"

namespace slidelink::render {

namespace {

#define SLIDELINK_X264_FUNCTIONS(X)                                                                     \
  X(x264_param_default_preset) X(x264_param_parse) X(x264_picture_init) X(x264_encoder_open)            \
  X(x264_encoder_headers) X(x264_encoder_encode) X(x264_encoder_delayed_frames) X(x264_encoder_close)

struct X264 {
#define SLIDELINK_MEMBER(f) decltype(&::f) f = nullptr;
  SLIDELINK_X264_FUNCTIONS(SLIDELINK_MEMBER)
#undef SLIDELINK_MEMBER
};

#define SLIDELINK_STR2(x) #x
#define SLIDELINK_STR(x) SLIDELINK_STR2(x)

// The libx264 this file was compiled against, by soname (its API is the
// build number's: x264_encoder_open is x264_encoder_open_164). Loaded when the
// first MP4 is opened, about 1 ms, so PNG-only runs never map it.
const X264& x264_or_throw() {
  static std::once_flag once;
  static X264 lib;
  static std::string error;
  std::call_once(once, [] {
    const char* name = "libx264.so." SLIDELINK_STR(X264_BUILD);
    void* h = ::dlopen(name, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      error = std::string("MP4: cannot load ") + name + " (" + ::dlerror() + "; Debian: apt-get install libx264-164)";
      return;
    }
#define SLIDELINK_LOAD(f)                                                              \
  lib.f = reinterpret_cast<decltype(&::f)>(::dlsym(h, SLIDELINK_STR(f)));              \
  if (!lib.f && error.empty()) error = std::string("MP4: ") + SLIDELINK_STR(f) + " not found in " + name;
    SLIDELINK_X264_FUNCTIONS(SLIDELINK_LOAD)
#undef SLIDELINK_LOAD
  });
  if (!error.empty()) throw RenderError(error);
  return lib;
}

class Mp4Sink final : public FrameSink {
 public:
  Mp4Sink(const std::string& path, const Mp4Options& opt, std::string params)
      : tmp_(path, ".mp4"), opt_(opt), params_(std::move(params)), x264_(&x264_or_throw()) {}

  ~Mp4Sink() override {
    if (enc_) x264_->x264_encoder_close(enc_);
    if (out_) std::fclose(out_);  // tmp_ then removes it
  }

  void open(int width, int height, int fps) override {
    if (width % 2 || height % 2)
      throw RenderError("MP4: size " + std::to_string(width) + "x" + std::to_string(height) +
                        " must be even in both directions (yuv420p)");
    if (fps <= 0) throw RenderError("MP4: fps must be positive");
    x264_param_t p;
    if (x264_->x264_param_default_preset(&p, opt_.preset.c_str(), nullptr) < 0)
      throw RenderError("MP4: unknown x264 preset '" + opt_.preset + "'");
    p.i_log_level = X264_LOG_ERROR;
    p.i_width = width, p.i_height = height, p.i_csp = X264_CSP_I420;
    p.i_fps_num = static_cast<std::uint32_t>(fps), p.i_fps_den = 1;
    p.i_timebase_num = 1, p.i_timebase_den = static_cast<std::uint32_t>(fps);
    p.b_vfr_input = 0;
    p.i_keyint_max = 2 * fps;
    if (opt_.bframes >= 0) p.i_bframe = opt_.bframes;  // -1 leaves the preset's
    // Automatic: every core but the renderer's (render_animation draws the
    // next frame meanwhile); one x264 thread on 2 cores took the least CPU and
    // wall time (docs/performance.md, "Rendering").
    const int cores = static_cast<int>(std::thread::hardware_concurrency());
    p.i_threads = opt_.threads > 0 ? opt_.threads : std::max(1, cores - 1);
    // Tags that match the conversion below: BT.709 matrix, limited range.
    p.vui.i_colorprim = 1, p.vui.i_transfer = 1, p.vui.i_colmatrix = 1, p.vui.b_fullrange = 0;
    p.b_repeat_headers = 0;  // SPS and PPS go in the avcC box
    p.b_annexb = 0;          // NAL units after 4-byte lengths, as MP4 stores them
    if (opt_.crf >= 0) p.rc.i_rc_method = X264_RC_CRF, p.rc.f_rf_constant = static_cast<float>(opt_.crf);
    else p.rc.i_rc_method = X264_RC_CQP, p.rc.i_qp_constant = opt_.qp;
    // No fades or cuts in a render: keyframes every 2 s and no weighted
    // prediction, so no lowres analysis under a constant quantizer. No
    // deblocking: sharp lines at qp 21 come out closer without it, for the
    // same size in 0.9 of the time (docs/log/rendering-passes.md, "Third pass").
    p.analyse.i_weighted_pred = X264_WEIGHTP_NONE;
    p.i_scenecut_threshold = 0;
    p.b_deblocking_filter = 0;
    for (const auto& [key, value] : x264_param_pairs(params_))  // the caller's last: they win
      if (x264_->x264_param_parse(&p, key.c_str(), value.c_str()) != 0)
        throw RenderError("MP4: bad x264 parameter '" + key + "=" + value + "'");
    enc_ = x264_->x264_encoder_open(&p);
    if (!enc_) throw RenderError("MP4: libx264 refused the settings for " + tmp_.final_path());

    x264_nal_t* nal = nullptr;
    int nn = 0;
    if (x264_->x264_encoder_headers(enc_, &nal, &nn) < 0) throw RenderError("MP4: no H.264 headers");
    const x264_nal_t *sps = nullptr, *pps = nullptr;
    for (int i = 0; i < nn; ++i) {
      if (nal[i].i_type == NAL_SPS) sps = &nal[i];
      if (nal[i].i_type == NAL_PPS) pps = &nal[i];
      if (nal[i].i_type == NAL_SEI) sei_.assign(nal[i].p_payload, nal[i].p_payload + nal[i].i_payload);
    }
    if (!sps || !pps) throw RenderError("MP4: libx264 gave no parameter sets");
    // Created now, written at finish(): a path that cannot be written fails
    // before the render, and a signal's handler finds the temporary to remove.
    out_ = std::fopen(tmp_.temp().c_str(), "wb");
    if (!out_) throw RenderError("MP4: cannot create " + tmp_.final_path() + ": " + std::strerror(errno));
    file_ = std::make_unique<Mp4File>(width, height, fps);
    file_->set_parameter_sets(sps->p_payload + 4, sps->i_payload - 4, pps->p_payload + 4, pps->i_payload - 4);
    width_ = width, height_ = height;
    y_.assign(static_cast<std::size_t>(width) * height, 0);
    u_.assign(static_cast<std::size_t>(width / 2) * (height / 2), 0);
    v_.assign(u_.size(), 0);
  }

  void write(const Image& img) override {
    if (!enc_) throw RenderError("MP4: write before open");
    if (img.width != width_ || img.height != height_) throw RenderError("MP4: frame size changed");
    rgba_to_yuv420p_bt709(img.rgba.data(), img.width, img.height, y_.data(), width_, u_.data(), width_ / 2,
                          v_.data(), width_ / 2);
    x264_picture_t pic;
    x264_->x264_picture_init(&pic);
    pic.img.i_csp = X264_CSP_I420, pic.img.i_plane = 3;
    pic.img.plane[0] = y_.data(), pic.img.plane[1] = u_.data(), pic.img.plane[2] = v_.data();
    pic.img.i_stride[0] = width_, pic.img.i_stride[1] = pic.img.i_stride[2] = width_ / 2;
    pic.i_pts = next_pts_++;
    encode(&pic);
  }

  void finish() override {
    if (!enc_) throw RenderError("MP4: finish before open");
    while (x264_->x264_encoder_delayed_frames(enc_) > 0) encode(nullptr);
    x264_->x264_encoder_close(enc_);
    enc_ = nullptr;
    file_->write(out_, tmp_.final_path());
    const int closed = std::fclose(out_);
    out_ = nullptr;
    if (closed != 0) throw RenderError("MP4: cannot write " + tmp_.final_path() + ": " + std::strerror(errno));
    commit_or_throw(tmp_);
  }

 private:
  // Encodes pic (nullptr: a delayed frame) and stores what x264 returns.
  void encode(x264_picture_t* pic) {
    x264_nal_t* nal = nullptr;
    int nn = 0;
    x264_picture_t out;
    const int n = x264_->x264_encoder_encode(enc_, &nal, &nn, pic, &out);
    if (n < 0) throw RenderError("MP4: libx264 failed on frame " + std::to_string(next_pts_ - 1));
    if (n == 0) return;
    const std::uint8_t* data = nal[0].p_payload;  // x264 lays a frame's NAL units out back to back
    if (!sei_.empty()) {  // x264's record of its settings, in the first frame as libavcodec puts it
      sei_.insert(sei_.end(), data, data + n);
      file_->add_sample(sei_.data(), sei_.size(), out.i_pts, out.i_dts, out.b_keyframe);
      sei_.clear();
      return;
    }
    file_->add_sample(data, static_cast<std::size_t>(n), out.i_pts, out.i_dts, out.b_keyframe);
  }

  AtomicPath tmp_;  // first member: the temporary is removed after the file is closed
  Mp4Options opt_;
  std::string params_;              // extra libx264 options
  const X264* x264_;                // its entry points
  x264_t* enc_ = nullptr;
  std::FILE* out_ = nullptr;        // the temporary file, from open() to finish()
  std::unique_ptr<Mp4File> file_;   // the samples until finish()
  std::vector<std::uint8_t> sei_;   // until the first frame
  ByteBuffer y_, u_, v_;            // the frame in yuv420p: width x height, and half that each way
  int width_ = 0, height_ = 0;
  std::int64_t next_pts_ = 0;       // frame index, in 1/fps
};

}  // namespace

std::vector<std::pair<std::string, std::string>> x264_param_pairs(const std::string& params) {
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t at = 0; at < params.size();) {
    const std::size_t end = std::min(params.find(':', at), params.size());
    const std::string kv = params.substr(at, end - at);
    const std::size_t eq = kv.find('=');
    if (!kv.empty()) out.emplace_back(kv.substr(0, eq), eq == kv.npos ? "1" : kv.substr(eq + 1));
    at = end + 1;
  }
  return out;
}

std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, const Mp4Options& opt) {
  return std::make_unique<Mp4Sink>(path, opt, std::string());
}

std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, const Mp4Options& opt, const std::string& x264_params) {
  return std::make_unique<Mp4Sink>(path, opt, x264_params);
}

}  // namespace slidelink::render
