#pragma once
// The map's one grid (docs/architecture.md §3): voxels of μ = voxel_size_m in the world frame,
// and ground nodes of kNodeCells × kNodeCells cells of one voxel column each. Every part takes
// its voxel, cell and node size from here — the flag map (Eq. 2), the segmentation's histogram
// bins, the MDB's cells, the texture jobs, the pager's nodes — and a map file stores it.

#include "core/geometry/node_key.hpp"

namespace terrascope {

struct GridConfig {
  double voxel_size_m = 0.10;  // μ
  double cell_size_m() const { return voxel_size_m; }  // an MDB cell is one voxel column
  double node_size_m() const { return kNodeCells * voxel_size_m; }
  bool operator==(const GridConfig&) const = default;
};

}  // namespace terrascope
