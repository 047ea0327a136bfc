#include "render/canvas.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <future>
#include <memory>
#include <vector>

namespace slidelink::render {

#ifndef SLIDELINK_ASSETS_DIR
#define SLIDELINK_ASSETS_DIR ""
#endif

std::string find_font() {
  std::vector<std::string> tried;
  if (const char* env = std::getenv("SLIDELINK_FONT"); env && *env) tried.emplace_back(env);
  if (*SLIDELINK_ASSETS_DIR) tried.push_back(std::string(SLIDELINK_ASSETS_DIR) + "/DejaVuSans.ttf");
  tried.emplace_back("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf");
  std::string list;
  for (const auto& p : tried) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return p;
    list += (list.empty() ? "" : ", ") + p;
  }
  throw RenderError("no TTF font found (tried " + list +
                    "); install Debian's fonts-dejavu-core or set SLIDELINK_FONT=/path/font.ttf");
}

// Canvas::Impl's, so not in the anonymous namespace.
namespace canvas_detail {

// Pixel box [x0, x1) x [y0, y1), top-left origin.
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool operator==(const Box&) const = default;
};
inline bool overlap(const Box& a, const Box& b) { return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1; }
inline Box unite(const Box& a, const Box& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

}  // namespace canvas_detail
using namespace canvas_detail;

namespace {

const char* kVertexShader = R"(#version 330 core
uniform mat4 proj;
layout(location = 0) in vec2 pos;
layout(location = 1) in vec2 uv;
layout(location = 2) in vec4 col;
out vec2 f_uv;
out vec4 f_col;
void main() { f_uv = uv; f_col = col; gl_Position = proj * vec4(pos, 0.0, 1.0); }
)";

const char* kFragmentShader = R"(#version 330 core
uniform sampler2D tex;
in vec2 f_uv;
in vec4 f_col;
out vec4 colour;
void main() { colour = f_col * texture(tex, f_uv); }
)";

GLuint compile_shader(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw RenderError(std::string("GL shader compile failed: ") + log);
  }
  return s;
}

// Markers of the static layer (Canvas::static_begin/end): never called.
void static_begin_cb(const ImDrawList*, const ImDrawCmd*) {}
void static_end_cb(const ImDrawList*, const ImDrawCmd*) {}

// 64-bit multiply-xor hash of a byte range, 8 bytes a step.
std::uint64_t mix(std::uint64_t h, const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (; n >= 8; n -= 8, p += 8) {
    std::uint64_t w;
    std::memcpy(&w, p, 8);
    h = (h ^ w) * 0x100000001B3ull;
    h ^= h >> 29;
  }
  for (; n > 0; --n, ++p) h = (h ^ *p) * 0x100000001B3ull;
  return h;
}

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

struct Canvas::Impl {
  int width = 0, height = 0;
  float font_px = 0;
  OSMesaContext osmesa = nullptr;
  // OSMesa's own colour buffer, kWindow x kWindow x 4 bytes: frames go to
  // target_tex, so its window is never drawn and a full-size one only cost
  // a 3.7 MB allocation and its page faults at 720p (docs/log/rendering-passes.md, "Third pass").
  static constexpr int kWindow = 16;
  ByteBuffer buffer;
  ImGuiContext* imgui = nullptr;
  std::unique_ptr<ImFontAtlas> fonts;  // the context's, which it does not own
  ImFont* body = nullptr;
  ImFont* title = nullptr;
  GLuint program = 0, vao = 0, vbo = 0, ibo = 0, font_tex = 0;
  GLint proj_loc = -1;
  std::function<void(ImGuiIO&)> input;  // set_input()
  std::uint64_t clear_hash = 0, drawn_hash = 0;  // this frame's clear; the last frame end_if_changed() drew
  // This frame's clears, done in draw(): the background, then the panel rectangle.
  Rgba bg{}, panel_colour{};
  Box panel{};
  // One draw command of this frame, in drawing order, in the one upload of all lists.
  struct Item {
    const ImDrawList* list;
    const ImDrawCmd* cmd;
    std::size_t vtx0, idx0;  // the list's first vertex and index in the upload
    bool is_static;
    Box box;  // pixels it can touch (vertex bounds, clipped, 1 px margin); computed only when needed
  };
  std::vector<Item> items;
  std::vector<ImDrawVert> vtx;  // all lists' vertices, uploaded at once
  std::vector<ImDrawIdx> idx;
  std::vector<Box> others;      // draw(): boxes of the non-static commands before the last static one
  // Frames are drawn into target_tex (framebuffer fbo), not OSMesa's own
  // buffer: a texture can be filled by a plain copy (glCopyImageSubData),
  // which llvmpipe does as a memcpy where any rectangle drawn or a
  // scissored clear costs it ~2 ms at 720p. layer_tex holds the clears and
  // the static layer of the last frame that drew them (docs/performance.md).
  GLuint fbo = 0, target_tex = 0, layer_tex = 0;
  std::uint64_t layer_hash = 0;
  bool layer_valid = false;
  bool layer_on = true;  // set_static_layer()
  Clock::time_point t_begin{};
  CanvasTimings timings;
  // set_partial(): end_if_changed() draws only the 64x64 tiles whose triangles changed.
  bool partial = false;
  std::vector<std::uint64_t> tile_hash, tile_drawn;  // per tile: this frame's, the last drawn

  void make_current_gl() {
    if (!OSMesaMakeCurrent(osmesa, buffer.data(), GL_UNSIGNED_BYTE, kWindow, kWindow))
      throw RenderError("OSMesaMakeCurrent failed");
    OSMesaPixelStore(OSMESA_Y_UP, 0);  // row 0 of the buffer is the top row
  }
  void make_current() {
    make_current_gl();
    ImGui::SetCurrentContext(imgui);
  }

  // Draws the frame and copies it into `out`.
  void rasterise(ImDrawData* dd, Image& out) {
    auto t0 = Clock::now();
    draw(dd);
    timings.submit_ms = ms_since(t0);
    t0 = Clock::now();
    if (out.width != width || out.height != height) out = Image(width, height);
    // The readback waits for the rasteriser; texture row 0 is the top row (make_target).
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
    timings.raster_ms = ms_since(t0);
    timings.copy_ms = 0;
    if (glGetError() != GL_NO_ERROR) throw RenderError("GL: drawing the frame failed");
  }

  // The whole frame from the target into `out` (set_partial()'s frames).
  void read_back(Image& out) {
    if (out.width != width || out.height != height) out = Image(width, height);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
    if (glGetError() != GL_NO_ERROR) throw RenderError("GL: drawing the frame failed");
  }

  // The framebuffer frames are drawn into. With the clip origin at the upper
  // left, Mesa maps and rasterises it exactly as OSMesa's own top-down buffer
  // (the same viewport transform and edge rule: the same pixels, tested against
  // frames of the previous renderer), and row 0 of the texture is the top row.
  // Scissors are then given from the top (scissor()).
  void make_target() {
    // GL 4.5 (ARB_clip_control): libOSMesa does not export it, Mesa has it.
    using ClipControl = void (*)(GLenum, GLenum);
    const auto clip_control = reinterpret_cast<ClipControl>(OSMesaGetProcAddress("glClipControl"));
    if (!clip_control) throw RenderError("GL: glClipControl is not available (need Mesa with GL 4.5)");
    clip_control(GL_UPPER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glGenTextures(1, &target_tex);
    glBindTexture(GL_TEXTURE_2D, target_tex);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, width, height);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target_tex, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw RenderError("GL: the frame's framebuffer is incomplete");
  }

  // glScissor of the rectangle that a bottom-left scissor (x, y, w, h) of a
  // height-row window covers.
  void scissor(GLint x, GLint y, GLsizei w, GLsizei h) const { glScissor(x, height - y - h, w, h); }

  // Copies box b between two of our textures (a memcpy per row in llvmpipe).
  void copy_box(GLuint from, GLuint to, const Box& b) {
    glCopyImageSubData(from, GL_TEXTURE_2D, 0, b.x0, b.y0, 0, to, GL_TEXTURE_2D, 0, b.x0, b.y0, 0, b.x1 - b.x0,
                       b.y1 - b.y0, 1);
  }

  // State and this frame's vertices and indices (all lists at once).
  void upload(const ImDrawData* dd) {
    set_state(dd);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vtx.size() * sizeof(ImDrawVert)), vtx.data(), GL_STREAM_DRAW);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(ImDrawIdx)), idx.data(),
                 GL_STREAM_DRAW);
  }

  void set_state(const ImDrawData* dd) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glViewport(0, 0, width, height);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    // Colour blends by alpha; destination alpha stays opaque over the opaque clear.
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDisable(GL_CULL_FACE);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(program);
    const float L = dd->DisplayPos.x, R = L + dd->DisplaySize.x;
    const float T = dd->DisplayPos.y, B = T + dd->DisplaySize.y;
    const float proj[16] = {2 / (R - L), 0, 0, 0, 0, 2 / (T - B), 0, 0, 0, 0, -1, 0,
                            (R + L) / (L - R), (T + B) / (B - T), 0, 1};
    glUniformMatrix4fv(proj_loc, 1, GL_FALSE, proj);
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  }

  // The background, then the panel rectangle (by a scissored clear: see begin()).
  void clear(bool with_panel) {
    glDisable(GL_SCISSOR_TEST);
    glClearColor(bg.r / 255.0f, bg.g / 255.0f, bg.b / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    if (with_panel && !panel.empty()) {
      glEnable(GL_SCISSOR_TEST);
      scissor(panel.x0, height - panel.y1, panel.x1 - panel.x0, panel.y1 - panel.y0);
      glClearColor(panel_colour.r / 255.0f, panel_colour.g / 255.0f, panel_colour.b / 255.0f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      glDisable(GL_SCISSOR_TEST);
    }
  }

  void draw_item(const ImDrawData* dd, const Item& it) {
    const ImDrawCmd& cmd = *it.cmd;
    if (cmd.UserCallback) {
      cmd.UserCallback(it.list, &cmd);
      return;
    }
    const float L = dd->DisplayPos.x, T = dd->DisplayPos.y;
    const float cx0 = cmd.ClipRect.x - L, cy0 = cmd.ClipRect.y - T;
    const float cx1 = cmd.ClipRect.z - L, cy1 = cmd.ClipRect.w - T;
    glEnable(GL_SCISSOR_TEST);
    // As a bottom-left scissor, rounded as it always was.
    scissor(static_cast<GLint>(cx0), static_cast<GLint>(height - cy1), static_cast<GLsizei>(cx1 - cx0),
            static_cast<GLsizei>(cy1 - cy0));
    glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(reinterpret_cast<std::intptr_t>(cmd.GetTexID())));
    glDrawElementsBaseVertex(
        GL_TRIANGLES, static_cast<GLsizei>(cmd.ElemCount), sizeof(ImDrawIdx) == 2 ? GL_UNSIGNED_SHORT : GL_UNSIGNED_INT,
        reinterpret_cast<void*>(static_cast<std::intptr_t>((it.idx0 + cmd.IdxOffset) * sizeof(ImDrawIdx))),
        static_cast<GLint>(it.vtx0 + cmd.VtxOffset));
  }

  // Pixels the command can touch: its vertices' bounds within its clip
  // rectangle, one pixel wider each way (rasterisation rules, AA fringes).
  Box bounds(const ImDrawData* dd, const Item& it) const {
    const ImDrawCmd& cmd = *it.cmd;
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    const ImDrawIdx* ix = it.list->IdxBuffer.Data + cmd.IdxOffset;
    const ImDrawVert* vx = it.list->VtxBuffer.Data + cmd.VtxOffset;
    for (unsigned i = 0; i < cmd.ElemCount; ++i) {
      const ImVec2 p = vx[ix[i]].pos;
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    const float L = dd->DisplayPos.x, T = dd->DisplayPos.y;
    x0 = std::max(x0, cmd.ClipRect.x) - L, x1 = std::min(x1, cmd.ClipRect.z) - L;
    y0 = std::max(y0, cmd.ClipRect.y) - T, y1 = std::min(y1, cmd.ClipRect.w) - T;
    if (!(x1 > x0 && y1 > y0)) return {};
    Box b{static_cast<int>(std::floor(x0)) - 1, static_cast<int>(std::floor(y0)) - 1,
          static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1};
    b.x0 = std::max(b.x0, 0), b.y0 = std::max(b.y0, 0), b.x1 = std::min(b.x1, width), b.y1 = std::min(b.y1, height);
    return b;
  }

  // The frame: clears, then every command in order; the static layer's
  // commands replaced by a copy of their pixels where that is exact
  // (Canvas::static_begin; docs/performance.md, "Rendering").
  void draw(ImDrawData* dd) {
    // All lists in one upload, so that commands can be drawn in any order.
    items.clear();
    vtx.clear();
    idx.clear();
    bool foreign_callback = false;
    for (int n = 0; n < dd->CmdListsCount; ++n) {
      const ImDrawList* cl = dd->CmdLists[n];
      const std::size_t v0 = vtx.size(), i0 = idx.size();
      vtx.insert(vtx.end(), cl->VtxBuffer.Data, cl->VtxBuffer.Data + cl->VtxBuffer.Size);
      idx.insert(idx.end(), cl->IdxBuffer.Data, cl->IdxBuffer.Data + cl->IdxBuffer.Size);
      bool in_static = false;  // a layer does not run across lists
      for (const ImDrawCmd& cmd : cl->CmdBuffer) {
        if (cmd.UserCallback == static_begin_cb || cmd.UserCallback == static_end_cb) {
          in_static = cmd.UserCallback == static_begin_cb;
          continue;
        }
        if (cmd.UserCallback) {
          foreign_callback = true;
        } else {
          const float cx0 = cmd.ClipRect.x - dd->DisplayPos.x, cy0 = cmd.ClipRect.y - dd->DisplayPos.y;
          const float cx1 = cmd.ClipRect.z - dd->DisplayPos.x, cy1 = cmd.ClipRect.w - dd->DisplayPos.y;
          if (cmd.ElemCount == 0 || cx1 <= cx0 || cy1 <= cy0) continue;
        }
        items.push_back({cl, &cmd, v0, i0, in_static && !cmd.UserCallback, {}});
      }
    }
    long last_static = -1;
    for (std::size_t i = 0; i < items.size(); ++i)
      if (items[i].is_static) last_static = static_cast<long>(i);
    // The layer: the clears and the static commands within their bounding
    // box (with the panel's), copied in over the background's clear. Exact
    // when no other command drawn before a static one may touch its box: then
    // every pixel gets the layer's commands before all others.
    const bool has_layer = last_static >= 0 || !panel.empty();
    bool exact = has_layer && layer_on && !foreign_callback;
    Box layer = panel;
    others.clear();
    for (long i = 0; exact && i <= last_static; ++i) {
      Item& it = items[static_cast<std::size_t>(i)];
      it.box = bounds(dd, it);
      if (it.box.empty()) continue;
      if (!it.is_static) {
        others.push_back(it.box);
        continue;
      }
      for (const Box& o : others) exact = exact && !overlap(o, it.box);
      layer = unite(layer, it.box);
    }
    upload(dd);
    if (!exact) {
      if (has_layer && layer_on) ++timings.cache_unsafe;
      clear(true);
      for (const Item& it : items) draw_item(dd, it);
      glDisable(GL_SCISSOR_TEST);
      return;
    }
    // The layer's identity: the clears and every static command's geometry.
    std::uint64_t h = mix(clear_hash, &layer, sizeof layer);
    for (const Item& it : items) {
      if (!it.is_static) continue;
      const ImDrawCmd& cmd = *it.cmd;
      h = mix(h, &cmd.ClipRect, sizeof cmd.ClipRect);
      const std::uint64_t k[2] = {reinterpret_cast<std::uintptr_t>(cmd.TextureId), cmd.ElemCount};
      h = mix(h, k, sizeof k);
      const ImDrawIdx* ix = it.list->IdxBuffer.Data + cmd.IdxOffset;
      const ImDrawVert* vx = it.list->VtxBuffer.Data + cmd.VtxOffset;
      for (unsigned i = 0; i < cmd.ElemCount; ++i) h = mix(h, &vx[ix[i]], sizeof(ImDrawVert));
    }
    if (layer_valid && h == layer_hash) {
      ++timings.cache_hits;
      clear(false);  // the layer's box covers the panel
      copy_box(layer_tex, target_tex, layer);
    } else {
      ++timings.cache_misses;
      clear(true);
      for (const Item& it : items)
        if (it.is_static) draw_item(dd, it);
      glDisable(GL_SCISSOR_TEST);
      if (!layer_tex) {
        glGenTextures(1, &layer_tex);
        glBindTexture(GL_TEXTURE_2D, layer_tex);
        glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, width, height);
      }
      copy_box(target_tex, layer_tex, layer);
      layer_valid = glGetError() == GL_NO_ERROR;
      layer_hash = h;
    }
    for (const Item& it : items)
      if (!it.is_static) draw_item(dd, it);
    glDisable(GL_SCISSOR_TEST);
  }

  // set_partial()'s frame: hashes each triangle (its vertices, texture and
  // clip) into the 64x64 tiles its clipped bounds (1 px wider: fringes,
  // rasterisation rules) touch, in drawing order, then clears and draws
  // only the tiles whose hash changed, under a scissor per rectangle of
  // them. False when no tile changed (the buffer is as it was).
  bool draw_changed_tiles(ImDrawData* dd) {
    constexpr int T = 64;
    const int tx = (width + T - 1) / T, ty = (height + T - 1) / T;
    tile_hash.assign(static_cast<std::size_t>(tx) * ty, clear_hash);
    const float L = dd->DisplayPos.x, Tp = dd->DisplayPos.y;
    for (int n = 0; n < dd->CmdListsCount; ++n) {
      const ImDrawList* cl = dd->CmdLists[n];
      for (const ImDrawCmd& cmd : cl->CmdBuffer) {
        if (cmd.UserCallback) {  // not ours to reason about: everything
          tile_drawn.clear();
          continue;
        }
        const float cx0 = std::max(0.0f, cmd.ClipRect.x - L), cy0 = std::max(0.0f, cmd.ClipRect.y - Tp);
        const float cx1 = std::min(float(width), cmd.ClipRect.z - L), cy1 = std::min(float(height), cmd.ClipRect.w - Tp);
        if (cx1 <= cx0 || cy1 <= cy0) continue;
        const std::uint64_t ch = mix(reinterpret_cast<std::uintptr_t>(cmd.TextureId) * 0x9E3779B97F4A7C15ull,
                                     &cmd.ClipRect, sizeof cmd.ClipRect);
        const ImDrawIdx* ix = cl->IdxBuffer.Data + cmd.IdxOffset;
        const ImDrawVert* vx = cl->VtxBuffer.Data + cmd.VtxOffset;
        for (unsigned i = 0; i + 2 < cmd.ElemCount; i += 3) {
          const ImDrawVert &a = vx[ix[i]], &b = vx[ix[i + 1]], &c = vx[ix[i + 2]];
          const float x0 = std::max(cx0, std::min({a.pos.x, b.pos.x, c.pos.x}) - L - 1);
          const float x1 = std::min(cx1, std::max({a.pos.x, b.pos.x, c.pos.x}) - L + 1);
          const float y0 = std::max(cy0, std::min({a.pos.y, b.pos.y, c.pos.y}) - Tp - 1);
          const float y1 = std::min(cy1, std::max({a.pos.y, b.pos.y, c.pos.y}) - Tp + 1);
          if (x1 <= x0 || y1 <= y0) continue;
          std::uint64_t th = mix(ch, &a, sizeof a);
          th = mix(th, &b, sizeof b);
          th = mix(th, &c, sizeof c);
          const int i0 = static_cast<int>(x0) / T, i1 = std::min(tx - 1, static_cast<int>(x1) / T);
          const int j0 = static_cast<int>(y0) / T, j1 = std::min(ty - 1, static_cast<int>(y1) / T);
          for (int j = j0; j <= j1; ++j)
            for (int k = i0; k <= i1; ++k) {
              std::uint64_t& h = tile_hash[static_cast<std::size_t>(j) * tx + k];
              h = (h ^ th) * 0x100000001B3ull;
              h ^= h >> 29;
            }
        }
      }
    }
    const bool all = tile_drawn.size() != tile_hash.size();
    // Rectangles of changed tiles: runs along a row, stacked where rows repeat them.
    struct R { int x0, y0, x1, y1; };
    std::vector<R> rects;
    for (int j = 0; j < ty; ++j)
      for (int k = 0; k < tx;) {
        const auto changed = [&](int kk) {
          const std::size_t t = static_cast<std::size_t>(j) * tx + kk;
          return all || tile_hash[t] != tile_drawn[t];
        };
        if (!changed(k)) { ++k; continue; }
        int e = k;
        while (e < tx && changed(e)) ++e;
        R r{k * T, j * T, std::min(width, e * T), std::min(height, (j + 1) * T)};
        bool stacked = false;
        for (R& o : rects)
          if (o.x0 == r.x0 && o.x1 == r.x1 && o.y1 == r.y0) { o.y1 = r.y1; stacked = true; break; }
        if (!stacked) rects.push_back(r);
        k = e;
      }
    tile_drawn = tile_hash;
    if (rects.empty()) return false;
    if (rects.size() > 12) {  // each rectangle is a pass over the draw data: one box instead
      R b = rects[0];
      for (const R& r : rects) b = {std::min(b.x0, r.x0), std::min(b.y0, r.y0), std::max(b.x1, r.x1), std::max(b.y1, r.y1)};
      rects.assign(1, b);
    }
    // Top-left based, as the target's rows are (make_target).
    auto scissor = [&](int x0, int y0, int x1, int y1) { glScissor(x0, y0, x1 - x0, y1 - y0); };
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glEnable(GL_SCISSOR_TEST);
    for (const R& r : rects) {
      scissor(r.x0, r.y0, r.x1, r.y1);
      glClearColor(bg.r / 255.0f, bg.g / 255.0f, bg.b / 255.0f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      const int px0 = std::max(r.x0, panel.x0), py0 = std::max(r.y0, panel.y0);
      const int px1 = std::min(r.x1, panel.x1), py1 = std::min(r.y1, panel.y1);
      if (!panel.empty() && px1 > px0 && py1 > py0) {
        scissor(px0, py0, px1, py1);
        glClearColor(panel_colour.r / 255.0f, panel_colour.g / 255.0f, panel_colour.b / 255.0f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
      }
    }
    set_state(dd);
    for (int n = 0; n < dd->CmdListsCount; ++n) {
      const ImDrawList* cl = dd->CmdLists[n];
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(cl->VtxBuffer.Size) * sizeof(ImDrawVert),
                   cl->VtxBuffer.Data, GL_STREAM_DRAW);
      glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(cl->IdxBuffer.Size) * sizeof(ImDrawIdx),
                   cl->IdxBuffer.Data, GL_STREAM_DRAW);
      for (const ImDrawCmd& cmd : cl->CmdBuffer) {
        if (cmd.UserCallback) {
          cmd.UserCallback(cl, &cmd);
          continue;
        }
        const int cx0 = static_cast<int>(cmd.ClipRect.x - L), cy0 = static_cast<int>(cmd.ClipRect.y - Tp);
        const int cx1 = static_cast<int>(cmd.ClipRect.z - L), cy1 = static_cast<int>(cmd.ClipRect.w - Tp);
        glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(reinterpret_cast<std::intptr_t>(cmd.GetTexID())));
        for (const R& r : rects) {
          const int x0 = std::max(cx0, r.x0), y0 = std::max(cy0, r.y0), x1 = std::min(cx1, r.x1), y1 = std::min(cy1, r.y1);
          if (x1 <= x0 || y1 <= y0) continue;
          scissor(x0, y0, x1, y1);
          glDrawElementsBaseVertex(
              GL_TRIANGLES, static_cast<GLsizei>(cmd.ElemCount),
              sizeof(ImDrawIdx) == 2 ? GL_UNSIGNED_SHORT : GL_UNSIGNED_INT,
              reinterpret_cast<void*>(static_cast<std::intptr_t>(cmd.IdxOffset * sizeof(ImDrawIdx))),
              static_cast<GLint>(cmd.VtxOffset));
        }
      }
    }
    glDisable(GL_SCISSOR_TEST);
    return true;
  }
};

Canvas::Canvas(int width, int height, float font_px) : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  if (width < 2 || height < 2 || width > 8192 || height > 8192)
    throw RenderError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                      " out of range [2, 8192]");
  I.width = width;
  I.height = height;
  I.font_px = font_px;
  const std::string font = find_font();
  // The font atlas (stb_truetype, ~12 ms) is built on a thread of its own
  // while this one starts Mesa (docs/log/rendering-passes.md, "Third pass", start-up).
  // An atlas is free of ImGui contexts (save the current one's allocation
  // count, which this thread leaves alone: no ImGui call until atlas.get()).
  std::future<std::unique_ptr<ImFontAtlas>> atlas = std::async(std::launch::async, [font, font_px] {
    auto a = std::make_unique<ImFontAtlas>();
    ImFontConfig cfg;
    cfg.OversampleH = 2;
    // Latin-1, Greek (theta), super/subscripts, the minus sign.
    static const ImWchar ranges[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2070, 0x209F, 0x2212, 0x2212, 0};
    const bool ok = a->AddFontFromFileTTF(font.c_str(), font_px, &cfg, ranges) &&
                    a->AddFontFromFileTTF(font.c_str(), font_px * 1.35f, &cfg, ranges);
    if (!ok) throw RenderError("cannot load font " + font);
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    a->GetTexDataAsRGBA32(&pixels, &w, &h);  // builds it
    return a;
  });
  I.buffer.assign(Impl::kWindow * Impl::kWindow * 4, 0);
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  I.osmesa = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!I.osmesa) throw RenderError("OSMesaCreateContextAttribs failed (need Mesa with GL 3.3 core)");

  try {
    I.make_current_gl();
    I.program = glCreateProgram();
    const GLuint vs = compile_shader(GL_VERTEX_SHADER, kVertexShader);
    const GLuint fs = compile_shader(GL_FRAGMENT_SHADER, kFragmentShader);
    glAttachShader(I.program, vs);
    glAttachShader(I.program, fs);
    glLinkProgram(I.program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(I.program, GL_LINK_STATUS, &ok);
    if (!ok) throw RenderError("GL program link failed");
    I.proj_loc = glGetUniformLocation(I.program, "proj");
    glUseProgram(I.program);
    glUniform1i(glGetUniformLocation(I.program, "tex"), 0);

    I.fonts = atlas.get();  // rethrows its RenderError
    I.imgui = ImGui::CreateContext(I.fonts.get());
    ImGui::SetCurrentContext(I.imgui);
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // no imgui.ini next to the user's files
    io.LogFilename = nullptr;
    io.BackendRendererName = "slidelink_osmesa";
    io.BackendFlags |= ImGuiBackendFlags_RendererHasVtxOffset;  // draw lists > 64k vertices
    io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
    I.body = io.Fonts->Fonts[0];
    I.title = io.Fonts->Fonts[1];
    unsigned char* pixels = nullptr;
    int tw = 0, th = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &tw, &th);  // built on the thread above

    glGenTextures(1, &I.font_tex);
    glBindTexture(GL_TEXTURE_2D, I.font_tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, tw, th, 0, GL_RGBA, GL_UNSIGNED_BYTE, pixels);
    io.Fonts->SetTexID(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(I.font_tex)));
    io.Fonts->ClearTexData();  // the GL texture is the copy we keep

    glGenVertexArrays(1, &I.vao);
    glBindVertexArray(I.vao);
    glGenBuffers(1, &I.vbo);
    glGenBuffers(1, &I.ibo);
    glBindBuffer(GL_ARRAY_BUFFER, I.vbo);
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert),
                          reinterpret_cast<void*>(offsetof(ImDrawVert, pos)));
    glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert),
                          reinterpret_cast<void*>(offsetof(ImDrawVert, uv)));
    glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(ImDrawVert),
                          reinterpret_cast<void*>(offsetof(ImDrawVert, col)));
    I.make_target();
    if (glGetError() != GL_NO_ERROR) throw RenderError("GL setup failed");
  } catch (...) {
    if (I.imgui) ImGui::DestroyContext(I.imgui);  // (nullptr would be the current context)
    OSMesaDestroyContext(I.osmesa);
    throw;
  }
}

Canvas::~Canvas() {
  Impl& I = *impl_;
  if (OSMesaMakeCurrent(I.osmesa, I.buffer.data(), GL_UNSIGNED_BYTE, Impl::kWindow, Impl::kWindow)) {
    glDeleteBuffers(1, &I.vbo);
    glDeleteBuffers(1, &I.ibo);
    glDeleteVertexArrays(1, &I.vao);
    glDeleteTextures(1, &I.font_tex);
    if (I.layer_tex) glDeleteTextures(1, &I.layer_tex);
    glDeleteTextures(1, &I.target_tex);
    glDeleteFramebuffers(1, &I.fbo);
    glDeleteProgram(I.program);
  }
  ImGui::DestroyContext(I.imgui);
  OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);  // release Mesa's framebuffer for our buffer
  OSMesaDestroyContext(I.osmesa);
}

int Canvas::width() const { return impl_->width; }
int Canvas::height() const { return impl_->height; }
float Canvas::font_px() const { return impl_->font_px; }
ImFont* Canvas::body_font() const { return impl_->body; }
ImFont* Canvas::title_font() const { return impl_->title; }

ImDrawList* Canvas::begin(Rgba bg, const float* panel, Rgba pc) {
  Impl& I = *impl_;
  I.t_begin = Clock::now();
  I.make_current();
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(static_cast<float>(I.width), static_cast<float>(I.height));
  if (I.input) {
    I.input(io);
  } else {
    io.DeltaTime = 1.0f / 30.0f;
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);  // no mouse: nothing hovers
  }
  I.bg = bg;
  I.panel = {};
  I.clear_hash = (static_cast<std::uint64_t>(bg.r) << 16 | bg.g << 8 | bg.b) * 0x9E3779B97F4A7C15ull;
  if (panel && panel[2] > panel[0] && panel[3] > panel[1]) {
    for (int i = 0; i < 4; ++i)
      I.clear_hash = (I.clear_hash ^ static_cast<std::uint64_t>(std::lround(panel[i]))) * 0x100000001B3ull;
    I.clear_hash ^= (static_cast<std::uint64_t>(pc.r) << 16 | pc.g << 8 | pc.b) << 24;
    // The scissor the panel was always cleared with (x, y from the bottom, w, h), as a box.
    const int sx = static_cast<int>(panel[0]), sy = static_cast<int>(I.height - panel[3]);
    const int sw = static_cast<int>(panel[2] - panel[0]), sh = static_cast<int>(panel[3] - panel[1]);
    I.panel = {sx, I.height - sy - sh, sx + sw, I.height - sy};
    I.panel_colour = pc;
  }
  ImGui::NewFrame();
  return ImGui::GetBackgroundDrawList();
}

void Canvas::end(Image& out) {
  Impl& I = *impl_;
  ImGui::Render();
  I.timings.build_ms = ms_since(I.t_begin);
  if (I.partial) {  // every tile, cleared and drawn
    I.tile_drawn.clear();
    I.draw_changed_tiles(ImGui::GetDrawData());
    I.read_back(out);
    return;
  }
  I.rasterise(ImGui::GetDrawData(), out);
}


bool Canvas::end_if_changed(Image& out) {
  Impl& I = *impl_;
  ImGui::Render();
  const ImDrawData* dd = ImGui::GetDrawData();
  std::uint64_t h = mix(I.clear_hash, &dd->DisplaySize, sizeof dd->DisplaySize);
  for (int n = 0; n < dd->CmdListsCount; ++n) {
    const ImDrawList* cl = dd->CmdLists[n];
    h = mix(h, cl->VtxBuffer.Data, static_cast<std::size_t>(cl->VtxBuffer.Size) * sizeof(ImDrawVert));
    h = mix(h, cl->IdxBuffer.Data, static_cast<std::size_t>(cl->IdxBuffer.Size) * sizeof(ImDrawIdx));
    for (const ImDrawCmd& cmd : cl->CmdBuffer) {
      h = mix(h, &cmd.ClipRect, sizeof cmd.ClipRect);
      const std::uint64_t k[4] = {reinterpret_cast<std::uintptr_t>(cmd.TextureId), cmd.VtxOffset, cmd.IdxOffset,
                                  cmd.ElemCount};
      h = mix(h, k, sizeof k);
    }
  }
  if (h == I.drawn_hash && out.width == I.width && out.height == I.height) return false;
  I.drawn_hash = h;
  I.timings.build_ms = ms_since(I.t_begin);
  if (I.partial) {
    if (!I.draw_changed_tiles(ImGui::GetDrawData())) return false;
    I.read_back(out);
    return true;
  }
  I.rasterise(ImGui::GetDrawData(), out);
  return true;
}

void Canvas::discard() { ImGui::EndFrame(); }

void Canvas::set_input(std::function<void(ImGuiIO&)> f) { impl_->input = std::move(f); }

void Canvas::static_begin(ImDrawList* dl) { dl->AddCallback(static_begin_cb, nullptr); }
void Canvas::static_end(ImDrawList* dl) { dl->AddCallback(static_end_cb, nullptr); }
const CanvasTimings& Canvas::timings() const { return impl_->timings; }
void Canvas::set_static_layer(bool on) { impl_->layer_on = on; }
void Canvas::set_partial(bool on) {
  impl_->partial = on;
  impl_->tile_drawn.clear();  // the next frame is drawn whole
}

}  // namespace slidelink::render
