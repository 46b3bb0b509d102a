#include "core/terrain/node_texture.hpp"

#include <algorithm>
#include <utility>

namespace terrascope {

std::size_t observed_texels(const NodeTexture& texture) {
  return static_cast<std::size_t>(
      std::count_if(texture.texels.begin(), texture.texels.end(), [](std::uint32_t t) { return texel_quality(t) > 0; }));
}

NodeTexture& TextureDatabase::get_or_create(NodeKey k) {
  auto it = textures_.find(k);
  if (it == textures_.end()) it = textures_.emplace(k, NodeTexture(k)).first;
  return it->second;
}

const NodeTexture* TextureDatabase::find(NodeKey k) const {
  const auto it = textures_.find(k);
  return it == textures_.end() ? nullptr : &it->second;
}

NodeTexture* TextureDatabase::find(NodeKey k) {
  const auto it = textures_.find(k);
  return it == textures_.end() ? nullptr : &it->second;
}

NodeTexture& TextureDatabase::insert(NodeTexture texture) {
  const NodeKey k = texture.key;
  return textures_.insert_or_assign(k, std::move(texture)).first->second;
}

std::optional<NodeTexture> TextureDatabase::remove(NodeKey k) {
  const auto it = textures_.find(k);
  if (it == textures_.end()) return std::nullopt;
  std::optional<NodeTexture> texture(std::move(it->second));
  textures_.erase(it);
  return texture;
}

}  // namespace terrascope
