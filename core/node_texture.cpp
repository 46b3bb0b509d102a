#include "core/node_texture.hpp"

namespace terrascope {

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

}  // namespace terrascope
