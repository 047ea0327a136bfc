#pragma once
// Our colours as ImGui's packed ones, for the draw lists (scene, plots).

#include <imgui.h>

#include "render/image.hpp"

namespace slidelink::render {

inline ImU32 im_col(Rgba c, int alpha = 255) { return IM_COL32(c.r, c.g, c.b, alpha); }

}  // namespace slidelink::render
