#include "render/canvas.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <imgui.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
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

}  // namespace

struct Canvas::Impl {
  int width = 0, height = 0;
  float font_px = 0;
  OSMesaContext osmesa = nullptr;
  std::vector<std::uint8_t> buffer;  // width*height*4, OSMesa's colour buffer, top row first
  ImGuiContext* imgui = nullptr;
  ImFont* body = nullptr;
  ImFont* title = nullptr;
  GLuint program = 0, vao = 0, vbo = 0, ibo = 0, font_tex = 0;
  GLint proj_loc = -1;
  std::function<void(ImGuiIO&)> input;  // set_input()
  std::uint64_t clear_hash = 0, drawn_hash = 0;  // this frame's clear; the last frame end_if_changed() drew
  // set_partial(): the clears wait for end_if_changed(), which draws only the changed tiles.
  bool partial = false;
  Rgba clear_bg{}, clear_panel_colour{};
  int clear_panel[4] = {0, 0, 0, 0};  // x0, y0, x1, y1 [px]; empty: none
  std::vector<std::uint64_t> tile_hash, tile_drawn;  // per 64x64 tile: this frame's, the last drawn

  void make_current() {
    if (!OSMesaMakeCurrent(osmesa, buffer.data(), GL_UNSIGNED_BYTE, width, height))
      throw RenderError("OSMesaMakeCurrent failed");
    OSMesaPixelStore(OSMESA_Y_UP, 0);  // row 0 of the buffer is the top row
    ImGui::SetCurrentContext(imgui);
  }

  void draw(ImDrawData* dd) {
    glViewport(0, 0, width, height);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    // Colour blends by alpha; destination alpha stays opaque over the opaque clear.
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDisable(GL_CULL_FACE);
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_SCISSOR_TEST);
    glUseProgram(program);
    const float L = dd->DisplayPos.x, R = L + dd->DisplaySize.x;
    const float T = dd->DisplayPos.y, B = T + dd->DisplaySize.y;
    const float proj[16] = {2 / (R - L), 0, 0, 0, 0, 2 / (T - B), 0, 0, 0, 0, -1, 0,
                            (R + L) / (L - R), (T + B) / (B - T), 0, 1};
    glUniformMatrix4fv(proj_loc, 1, GL_FALSE, proj);
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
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
        const float cx0 = cmd.ClipRect.x - L, cy0 = cmd.ClipRect.y - T;
        const float cx1 = cmd.ClipRect.z - L, cy1 = cmd.ClipRect.w - T;
        if (cx1 <= cx0 || cy1 <= cy0) continue;
        // GL scissor is bottom-left based.
        glScissor(static_cast<GLint>(cx0), static_cast<GLint>(height - cy1),
                  static_cast<GLsizei>(cx1 - cx0), static_cast<GLsizei>(cy1 - cy0));
        glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(reinterpret_cast<std::intptr_t>(cmd.GetTexID())));
        glDrawElementsBaseVertex(
            GL_TRIANGLES, static_cast<GLsizei>(cmd.ElemCount),
            sizeof(ImDrawIdx) == 2 ? GL_UNSIGNED_SHORT : GL_UNSIGNED_INT,
            reinterpret_cast<void*>(static_cast<std::intptr_t>(cmd.IdxOffset * sizeof(ImDrawIdx))),
            static_cast<GLint>(cmd.VtxOffset));
      }
    }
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
    auto scissor = [&](int x0, int y0, int x1, int y1) {  // top-left based in, GL's bottom-left out
      glScissor(x0, height - y1, x1 - x0, y1 - y0);
    };
    glEnable(GL_SCISSOR_TEST);
    for (const R& r : rects) {
      scissor(r.x0, r.y0, r.x1, r.y1);
      glClearColor(clear_bg.r / 255.0f, clear_bg.g / 255.0f, clear_bg.b / 255.0f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      const int px0 = std::max(r.x0, clear_panel[0]), py0 = std::max(r.y0, clear_panel[1]);
      const int px1 = std::min(r.x1, clear_panel[2]), py1 = std::min(r.y1, clear_panel[3]);
      if (px1 > px0 && py1 > py0) {
        scissor(px0, py0, px1, py1);
        glClearColor(clear_panel_colour.r / 255.0f, clear_panel_colour.g / 255.0f, clear_panel_colour.b / 255.0f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
      }
    }
    glViewport(0, 0, width, height);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDisable(GL_CULL_FACE);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(program);
    const float R_ = L + dd->DisplaySize.x, B = Tp + dd->DisplaySize.y;
    const float proj[16] = {2 / (R_ - L), 0, 0, 0, 0, 2 / (Tp - B), 0, 0, 0, 0, -1, 0,
                            (R_ + L) / (L - R_), (Tp + B) / (B - Tp), 0, 1};
    glUniformMatrix4fv(proj_loc, 1, GL_FALSE, proj);
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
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
  I.buffer.assign(static_cast<std::size_t>(width) * height * 4, 0);
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  I.osmesa = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!I.osmesa) throw RenderError("OSMesaCreateContextAttribs failed (need Mesa with GL 3.3 core)");

  I.imgui = ImGui::CreateContext();
  try {
    I.make_current();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // no imgui.ini next to the user's files
    io.LogFilename = nullptr;
    io.BackendRendererName = "slidelink_osmesa";
    io.BackendFlags |= ImGuiBackendFlags_RendererHasVtxOffset;  // draw lists > 64k vertices
    io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
    ImFontConfig cfg;
    cfg.OversampleH = 2;
    // Latin-1, Greek (theta), super/subscripts, the minus sign.
    static const ImWchar ranges[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2070, 0x209F, 0x2212, 0x2212, 0};
    I.body = io.Fonts->AddFontFromFileTTF(font.c_str(), font_px, &cfg, ranges);
    I.title = io.Fonts->AddFontFromFileTTF(font.c_str(), font_px * 1.35f, &cfg, ranges);
    if (!I.body || !I.title) throw RenderError("cannot load font " + font);
    unsigned char* pixels = nullptr;
    int tw = 0, th = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &tw, &th);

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
    if (glGetError() != GL_NO_ERROR) throw RenderError("GL setup failed");
  } catch (...) {
    ImGui::DestroyContext(I.imgui);
    OSMesaDestroyContext(I.osmesa);
    throw;
  }
}

Canvas::~Canvas() {
  Impl& I = *impl_;
  if (OSMesaMakeCurrent(I.osmesa, I.buffer.data(), GL_UNSIGNED_BYTE, I.width, I.height)) {
    glDeleteBuffers(1, &I.vbo);
    glDeleteBuffers(1, &I.ibo);
    glDeleteVertexArrays(1, &I.vao);
    glDeleteTextures(1, &I.font_tex);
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
  I.make_current();
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(static_cast<float>(I.width), static_cast<float>(I.height));
  if (I.input) {
    I.input(io);
  } else {
    io.DeltaTime = 1.0f / 30.0f;
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);  // no mouse: nothing hovers
  }
  if (!I.partial) {
    glClearColor(bg.r / 255.0f, bg.g / 255.0f, bg.b / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  I.clear_bg = bg, I.clear_panel_colour = pc;
  for (int i = 0; i < 4; ++i) I.clear_panel[i] = 0;
  I.clear_hash = (static_cast<std::uint64_t>(bg.r) << 16 | bg.g << 8 | bg.b) * 0x9E3779B97F4A7C15ull;
  if (panel && panel[2] > panel[0] && panel[3] > panel[1]) {
    for (int i = 0; i < 4; ++i)
      I.clear_hash = (I.clear_hash ^ static_cast<std::uint64_t>(std::lround(panel[i]))) * 0x100000001B3ull;
    I.clear_hash ^= (static_cast<std::uint64_t>(pc.r) << 16 | pc.g << 8 | pc.b) << 24;
    for (int i = 0; i < 4; ++i) I.clear_panel[i] = static_cast<int>(panel[i]);
  }
  if (!I.partial && panel && panel[2] > panel[0] && panel[3] > panel[1]) {
    glEnable(GL_SCISSOR_TEST);
    glScissor(static_cast<GLint>(panel[0]), static_cast<GLint>(I.height - panel[3]),
              static_cast<GLsizei>(panel[2] - panel[0]), static_cast<GLsizei>(panel[3] - panel[1]));
    glClearColor(pc.r / 255.0f, pc.g / 255.0f, pc.b / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glDisable(GL_SCISSOR_TEST);
  }
  ImGui::NewFrame();
  return ImGui::GetBackgroundDrawList();
}

void Canvas::end(Image& out) {
  Impl& I = *impl_;
  ImGui::Render();
  if (I.partial) {  // begin() left the clears to us: every tile, cleared and drawn
    I.tile_drawn.clear();
    I.draw_changed_tiles(ImGui::GetDrawData());
  } else {
    I.draw(ImGui::GetDrawData());
  }
  glFinish();  // the buffer is valid only after this
  if (out.width != I.width || out.height != I.height) out = Image(I.width, I.height);
  std::memcpy(out.rgba.data(), I.buffer.data(), I.buffer.size());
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
  if (I.partial) {
    if (!I.draw_changed_tiles(ImGui::GetDrawData())) return false;
    glFinish();
    if (out.width != I.width || out.height != I.height) out = Image(I.width, I.height);
    std::memcpy(out.rgba.data(), I.buffer.data(), I.buffer.size());
    return true;
  }
  I.draw(ImGui::GetDrawData());
  glFinish();
  if (out.width != I.width || out.height != I.height) out = Image(I.width, I.height);
  std::memcpy(out.rgba.data(), I.buffer.data(), I.buffer.size());
  return true;
}

void Canvas::discard() { ImGui::EndFrame(); }

void Canvas::set_input(std::function<void(ImGuiIO&)> f) { impl_->input = std::move(f); }

void Canvas::set_partial(bool on) {
  impl_->partial = on;
  impl_->tile_drawn.clear();  // the next frame is drawn whole
}

}  // namespace slidelink::render
