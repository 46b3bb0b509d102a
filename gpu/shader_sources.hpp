#pragma once
// The GLSL sources of resources/shaders/, compiled into the library (docs/style.md §12): the build
// turns each .comp into a generated .cpp (cmake/EmbedShader.cmake), rebuilt when it changes.

#include <string_view>

namespace terrascope::gpu::shaders {

extern const std::string_view kPaintNodeTexture;  // paint_node_texture.comp

}  // namespace terrascope::gpu::shaders
