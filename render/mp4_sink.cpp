// H.264/MP4 writer through libavcodec + libavformat.
#include <dlfcn.h>

#include <algorithm>
#include <cstdio>
#include <future>
#include <memory>
#include <thread>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
}

#include "render/frame_sink.hpp"
#include "render/temp_path.hpp"
#include "render/yuv.hpp"

namespace slidelink::render {

namespace {

// libav* (about 140 libraries with its codecs' dependencies, 80-90 ms to load)
// is opened with dlopen when the first MP4 sink is made, on a thread of its
// own: PNG-only runs never load it, MP4 runs load it while the simulation and
// the canvas start (docs/performance.md, "Second pass", start-up).
#define SLIDELINK_LIBAV_FUNCTIONS(X)                                                                    \
  X(av_strerror) X(av_log_set_level) X(av_dict_set) X(av_dict_free) X(av_opt_set) X(av_opt_set_int)     \
  X(av_frame_alloc) X(av_frame_free) X(av_frame_get_buffer) X(av_frame_make_writable) X(av_packet_alloc) \
  X(av_packet_free) X(av_packet_rescale_ts) X(avcodec_find_encoder_by_name) X(avcodec_alloc_context3)   \
  X(avcodec_free_context) X(avcodec_open2) X(avcodec_parameters_from_context) X(avcodec_send_frame)     \
  X(avcodec_receive_packet) X(avformat_alloc_output_context2) X(avformat_free_context)                 \
  X(avformat_new_stream) X(avformat_write_header) X(av_interleaved_write_frame) X(av_write_trailer)     \
  X(avio_open) X(avio_closep)

struct Libav {
#define SLIDELINK_MEMBER(f) decltype(&::f) f = nullptr;
  SLIDELINK_LIBAV_FUNCTIONS(SLIDELINK_MEMBER)
#undef SLIDELINK_MEMBER
};

#define SLIDELINK_STR2(x) #x
#define SLIDELINK_STR(x) SLIDELINK_STR2(x)

// The libraries this file was compiled against, by soname; RenderError if absent.
Libav load_libav() {
  const char* names[] = {"libavutil.so." SLIDELINK_STR(LIBAVUTIL_VERSION_MAJOR),
                         "libavcodec.so." SLIDELINK_STR(LIBAVCODEC_VERSION_MAJOR),
                         "libavformat.so." SLIDELINK_STR(LIBAVFORMAT_VERSION_MAJOR)};
  void* h[3] = {};
  for (int i = 0; i < 3; ++i)
    if (!(h[i] = ::dlopen(names[i], RTLD_NOW | RTLD_LOCAL)))
      throw RenderError(std::string("MP4: cannot load ") + names[i] + " (" + ::dlerror() +
                        "; Debian: apt-get install libavcodec59 libavformat59)");
  Libav av;
#define SLIDELINK_LOAD(f)                                                                     \
  for (void* lib : h)                                                                         \
    if (!av.f) av.f = reinterpret_cast<decltype(&::f)>(::dlsym(lib, #f));                      \
  if (!av.f) throw RenderError("MP4: " #f " not found in libavutil/libavcodec/libavformat");
  SLIDELINK_LIBAV_FUNCTIONS(SLIDELINK_LOAD)
#undef SLIDELINK_LOAD
  av.av_log_set_level(AV_LOG_ERROR);  // libx264/mp4 chatter is not for our users
  return av;  // the handles stay open: the process uses them until it exits
}

// Starts the load once; every sink waits on the same result.
std::shared_future<Libav> libav_future() {
  static const std::shared_future<Libav> f = std::async(std::launch::async, load_libav).share();
  return f;
}

class Mp4Sink final : public FrameSink {
 public:
  Mp4Sink(const std::string& path, const Mp4Options& opt, std::string params)
      : tmp_(path, ".mp4"), opt_(opt), params_(std::move(params)), loading_(libav_future()) {}

  ~Mp4Sink() override { release(); }

  void open(int width, int height, int fps) override {
    if (width % 2 || height % 2)
      throw RenderError("MP4: size " + std::to_string(width) + "x" + std::to_string(height) +
                        " must be even in both directions (yuv420p)");
    if (fps <= 0) throw RenderError("MP4: fps must be positive");
    width_ = width, height_ = height;
    av_ = &loading_.get();  // rethrows the loader's RenderError
    codec_ = av_->avcodec_find_encoder_by_name("libx264");
    if (!codec_)
      throw RenderError("MP4: the H.264 encoder libx264 is not available in this libavcodec "
                        "(Debian: install libavcodec59 built with libx264)");
    check(av_->avformat_alloc_output_context2(&fmt_, nullptr, "mp4", tmp_.temp().c_str()), "output context");
    enc_ = av_->avcodec_alloc_context3(codec_);
    if (!enc_) throw RenderError("MP4: out of memory");
    enc_->width = width;
    enc_->height = height;
    enc_->time_base = AVRational{1, fps};
    enc_->framerate = AVRational{fps, 1};
    enc_->pix_fmt = AV_PIX_FMT_YUV420P;
    enc_->gop_size = 2 * fps;
    enc_->max_b_frames = opt_.bframes;  // -1 leaves the preset's
    // Automatic: every core but the renderer's (render_animation draws the
    // next frame meanwhile); one x264 thread on 2 cores took the least CPU and
    // wall time (docs/performance.md, "Rendering").
    const int cores = static_cast<int>(std::thread::hardware_concurrency());
    enc_->thread_count = opt_.threads > 0 ? opt_.threads : std::max(1, cores - 1);
    // Tags that match the conversion below: BT.709 matrix, limited range.
    enc_->color_range = AVCOL_RANGE_MPEG;
    enc_->colorspace = AVCOL_SPC_BT709;
    enc_->color_primaries = AVCOL_PRI_BT709;
    enc_->color_trc = AVCOL_TRC_BT709;
    if (fmt_->oformat->flags & AVFMT_GLOBALHEADER) enc_->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    av_->av_opt_set(enc_->priv_data, "preset", opt_.preset.c_str(), 0);
    if (opt_.crf >= 0) av_->av_opt_set_int(enc_->priv_data, "crf", opt_.crf, 0);
    else av_->av_opt_set_int(enc_->priv_data, "qp", opt_.qp, 0);
    // No fades or cuts in a render: keyframes every 2 s (gop_size) and no
    // weighted prediction, so no lowres analysis under a constant quantizer.
    // The caller's parameters come last and win.
    const std::string params = "weightp=0:scenecut=0" + (params_.empty() ? "" : ":" + params_);
    if (av_->av_opt_set(enc_->priv_data, "x264-params", params.c_str(), 0) < 0)
      throw RenderError("MP4: bad x264 parameters '" + params_ + "'");
    check(av_->avcodec_open2(enc_, codec_, nullptr), "opening libx264");

    st_ = av_->avformat_new_stream(fmt_, nullptr);
    if (!st_) throw RenderError("MP4: cannot add a stream");
    st_->time_base = enc_->time_base;
    st_->avg_frame_rate = enc_->framerate;
    check(av_->avcodec_parameters_from_context(st_->codecpar, enc_), "stream parameters");

    check(av_->avio_open(&fmt_->pb, tmp_.temp().c_str(), AVIO_FLAG_WRITE), "creating " + tmp_.final_path());
    AVDictionary* mux_opts = nullptr;
    av_->av_dict_set(&mux_opts, "movflags", "+faststart", 0);
    const int rc = av_->avformat_write_header(fmt_, &mux_opts);
    av_->av_dict_free(&mux_opts);
    check(rc, "writing header");

    frame_ = av_->av_frame_alloc();
    pkt_ = av_->av_packet_alloc();
    if (!frame_ || !pkt_) throw RenderError("MP4: out of memory");
    frame_->format = AV_PIX_FMT_YUV420P;
    frame_->width = width;
    frame_->height = height;
    frame_->color_range = AVCOL_RANGE_MPEG;
    frame_->colorspace = AVCOL_SPC_BT709;
    frame_->color_primaries = AVCOL_PRI_BT709;
    frame_->color_trc = AVCOL_TRC_BT709;
    check(av_->av_frame_get_buffer(frame_, 0), "frame buffer");

  }

  void write(const Image& img) override {
    if (!fmt_) throw RenderError("MP4: write before open");
    if (img.width != width_ || img.height != height_) throw RenderError("MP4: frame size changed");
    check(av_->av_frame_make_writable(frame_), "frame buffer");
    rgba_to_yuv420p_bt709(img.rgba.data(), img.width, img.height, frame_->data[0], frame_->linesize[0],
                          frame_->data[1], frame_->linesize[1], frame_->data[2], frame_->linesize[2]);
    frame_->pts = next_pts_++;
    check(av_->avcodec_send_frame(enc_, frame_), "encoding");
    drain();
  }

  void finish() override {
    if (!fmt_) throw RenderError("MP4: finish before open");
    check(av_->avcodec_send_frame(enc_, nullptr), "flushing encoder");
    drain();
    check(av_->av_write_trailer(fmt_), "writing trailer");
    check(av_->avio_closep(&fmt_->pb), "closing " + tmp_.final_path());
    release();
    commit_or_throw(tmp_);
  }

 private:
  void check(int rc, const std::string& what) {
    if (rc >= 0) return;
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av_->av_strerror(rc, buf, sizeof buf);
    throw RenderError("MP4 " + tmp_.final_path() + ": " + what + ": " + buf);
  }

  void drain() {
    for (;;) {
      const int rc = av_->avcodec_receive_packet(enc_, pkt_);
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      check(rc, "encoding");
      if (pkt_->duration <= 0) pkt_->duration = 1;  // one frame, in the codec's time base
      av_->av_packet_rescale_ts(pkt_, enc_->time_base, st_->time_base);
      pkt_->stream_index = st_->index;
      const int wr = av_->av_interleaved_write_frame(fmt_, pkt_);  // takes the packet's reference
      check(wr, "writing packet");
    }
  }

  void release() {
    if (!av_) return;  // never opened: nothing was allocated
    av_->av_frame_free(&frame_);
    av_->av_packet_free(&pkt_);
    av_->avcodec_free_context(&enc_);
    if (fmt_) {
      if (fmt_->pb) av_->avio_closep(&fmt_->pb);
      av_->avformat_free_context(fmt_);
      fmt_ = nullptr;
    }
  }

  AtomicPath tmp_;  // first member: the temporary is removed after the file is closed
  Mp4Options opt_;
  std::string params_;  // extra libx264 options
  std::shared_future<Libav> loading_;  // libav*, loaded on a thread (see libav_future)
  const Libav* av_ = nullptr;          // its entry points, set by open()
  const AVCodec* codec_ = nullptr;
  AVFormatContext* fmt_ = nullptr;
  AVCodecContext* enc_ = nullptr;
  AVStream* st_ = nullptr;
  AVFrame* frame_ = nullptr;
  AVPacket* pkt_ = nullptr;
  int width_ = 0, height_ = 0;
  std::int64_t next_pts_ = 0;  // frame index, in 1/fps
};

}  // namespace

std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, const Mp4Options& opt) {
  return std::make_unique<Mp4Sink>(path, opt, std::string());
}

std::unique_ptr<FrameSink> make_mp4_sink(const std::string& path, const Mp4Options& opt, const std::string& x264_params) {
  return std::make_unique<Mp4Sink>(path, opt, x264_params);
}

}  // namespace slidelink::render
