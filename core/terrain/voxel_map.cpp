#include "core/terrain/voxel_map.hpp"

#include <utility>

namespace terrascope {

void VoxelMap::add(const ColoredVoxel& v) {
  const NodeKey k = node_of(v.key);
  if (last_ == nullptr || last_->key != k) {  // consecutive voxels mostly share a chunk
    auto [it, created] = chunks_.try_emplace(k);
    if (created) {
      it->second.key = k;
      it->second.voxels.reserve(4096);  // address space only: pages are touched as voxels arrive
    }
    last_ = &it->second;
  }
  VoxelChunk& chunk = *last_;
  if (!chunk.dirty) {
    chunk.dirty = true;
    dirty_.push_back(k);
  }
  chunk.voxels.push_back(v);
  ++chunk.revision;
  ++size_;
}

void VoxelMap::add(std::span<const ColoredVoxel> voxels) {
  for (const ColoredVoxel& v : voxels) add(v);
}

const VoxelChunk* VoxelMap::find(NodeKey k) const {
  const auto it = chunks_.find(k);
  return it == chunks_.end() ? nullptr : &it->second;
}

std::vector<NodeKey> VoxelMap::take_dirty() {
  for (const NodeKey& k : dirty_) chunks_.at(k).dirty = false;
  return std::exchange(dirty_, {});
}

std::vector<ColoredVoxel> VoxelMap::remove(NodeKey k) {
  const auto it = chunks_.find(k);
  if (it == chunks_.end()) return {};
  std::vector<ColoredVoxel> voxels = std::move(it->second.voxels);
  if (last_ == &it->second) last_ = nullptr;
  if (it->second.dirty) std::erase(dirty_, k);
  size_ -= voxels.size();
  chunks_.erase(it);
  return voxels;
}

std::size_t VoxelMap::memory_bytes() const {
  std::size_t bytes = chunks_.size() * (sizeof(VoxelChunk) + sizeof(NodeKey) + 2 * sizeof(void*));
  for (const auto& [key, chunk] : chunks_) bytes += chunk.voxels.capacity() * sizeof(ColoredVoxel);
  return bytes;
}

}  // namespace terrascope
