#pragma once
// The texture stage (Eq. 3): paints each batch's texture jobs into the TDB with the painter it
// makes on its own thread (a GL painter's context is current there) and, with a store, pages
// textures in and out and hands the due ones to the writer.

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/pipeline/stage_queues.hpp"
#include "core/store/terrain_pager.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/terrain/texture_job.hpp"

namespace terrascope {

struct TextureStageConfig {
  std::function<std::unique_ptr<TexturePainter>()> make_painter;
  std::optional<std::filesystem::path> store_path;  // with a store: the map the writer writes
  PagingConfig paging;
};

class TextureStage {
 public:
  TextureStage(TextureDatabase& tdb, StageShared& shared, TextureStageConfig config)
      : tdb_(tdb), shared_(shared), config_(std::move(config)) {}
  void run(WorkQueue& in, WorkQueue& out);
  const std::string& painter_name() const { return painter_name_; }  // once run() has made it

 private:
  void paint(StageWork& work, TexturePainter& painter, TexturePager* pager);

  TextureDatabase& tdb_;
  StageShared& shared_;
  TextureStageConfig config_;
  std::string painter_name_;
};

}  // namespace terrascope
