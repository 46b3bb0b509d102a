#pragma once
// The terrain stage: registers each batch (Eq. 1, Eq. 2), segments its new voxels and updates
// the PDB and MDB (TerrainBuilder), makes the texture jobs and, with a store, pages nodes in and
// out and fills the batch's StoreBatch. Owns the registration and the terrain while it runs.

#include <cstdint>
#include <filesystem>
#include <optional>

#include "core/base/error.hpp"
#include "core/pipeline/stage_queues.hpp"
#include "core/store/terrain_pager.hpp"
#include "core/terrain/registration.hpp"
#include "core/terrain/terrain_builder.hpp"

namespace terrascope {

struct TerrainStageConfig {
  bool deltas = false;     // every report carries a TerrainDelta
  bool texturing = false;  // hand the terrain's texture jobs on
  // With a store: the map the writer writes, how nodes page, the map index of the first batch
  // and whether the map has its anchor already.
  std::optional<std::filesystem::path> store_path;
  PagingConfig paging;
  std::int64_t first_map_index = 0;
  bool anchor_stored = false;
};

class TerrainStage {
 public:
  TerrainStage(Registration& registration, TerrainBuilder& terrain, Diagnostics& diagnostics, StageShared& shared,
               TerrainStageConfig config)
      : registration_(registration), terrain_(terrain), diagnostics_(diagnostics), shared_(shared),
        config_(std::move(config)) {}
  void run(BatchQueue& in, WorkQueue& out);

 private:
  StageWork process(const ReadBatch& item, std::size_t dropped, TerrainPager* pager);

  Registration& registration_;
  TerrainBuilder& terrain_;
  Diagnostics& diagnostics_;
  StageShared& shared_;
  TerrainStageConfig config_;
  std::int64_t map_index_ = 0;
};

}  // namespace terrascope
