// The threaded pipeline: lossless playback, drop-oldest live input (counted, never a stall),
// bad batches that are reported while processing goes on, and errors that reach the caller.

#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>
#include <memory>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/logs/kitti_raw_reader.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
#include "sim/sim_source.hpp"
#include "core/terrain/texture_painter_cpu.hpp"
#include "kitti_fixture.hpp"

namespace terrascope {
namespace {

enum class Kind { kGround, kEmpty, kFarAway };

// A robot standing still at a fixed fix; each batch is a 10 m disc of ground 1.8 m below the
// LiDAR (or nothing, or points 5 km away), 0.1 s apart.
class ScriptedSource final : public BatchSource {
 public:
  explicit ScriptedSource(std::vector<Kind> script)
      : script_(std::move(script)), rig_(std::make_shared<RigCalibration>()) {}

  std::string name() const override { return "scripted"; }
  std::size_t size() const override { return script_.size(); }
  std::int64_t stamp_ns(std::size_t i) const override { return static_cast<std::int64_t>(i) * 100'000'000; }
  std::shared_ptr<const RigCalibration> rig() const override { return rig_; }
  const Diagnostics& diagnostics() const override { return diagnostics_; }

  SensorBatch read(std::size_t i) override {
    if (throw_at_ && i == *throw_at_) throw IoError("scripted: batch " + std::to_string(i) + " is unreadable");
    SensorBatch b;
    b.index = i;
    b.stamp_ns = stamp_ns(i);
    b.rig = rig_;
    for (const std::int64_t dt : {-50'000'000L, 0L, 50'000'000L}) {
      NavSample n;
      n.stamp_ns = b.stamp_ns + dt;
      n.lat_deg = 37.5, n.lon_deg = 127.0, n.alt_m = 40.0;
      b.nav.push_back(n);
    }
    const float offset = script_[i] == Kind::kFarAway ? 5000.0F : 0.0F;
    if (script_[i] != Kind::kEmpty) {
      // Each batch shifts the disc by a fraction of a voxel so later batches still open voxels.
      const float shift = 0.013F * static_cast<float>(i % 7);
      for (float y = -10; y < 10; y += 0.1F) {
        for (float x = -10; x < 10; x += 0.1F) b.lidar.points.push_back({x + offset + shift, y + shift, -1.8F, 0.5F});
      }
      b.lidar.firings.push_back({b.stamp_ns, 0, static_cast<std::uint32_t>(b.lidar.points.size())});
    }
    reads_.fetch_add(1);
    return b;
  }

  std::optional<std::size_t> throw_at_;
  std::atomic<std::size_t> reads_{0};

 private:
  std::vector<Kind> script_;
  std::shared_ptr<RigCalibration> rig_;
  Diagnostics diagnostics_;
};

TEST(TerrainPipeline, PlaybackIsLosslessAndInOrder) {
  ScriptedSource source(std::vector<Kind>(30, Kind::kGround));
  PipelineConfig config;
  config.queue_capacity = 2;
  TerrainPipeline pipeline(source, config);
  std::vector<std::size_t> seen;
  const PipelineTotals totals = pipeline.run([&](const BatchReport& r) { seen.push_back(r.index); });
  ASSERT_EQ(seen.size(), 30U);
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], i);
  EXPECT_EQ(totals.batches, 30U);
  EXPECT_EQ(totals.batches_dropped, 0U);
  EXPECT_LE(totals.queue_high_water, 2U);
  EXPECT_GT(pipeline.terrain().mdb().nodes().size(), 0U);
}

// Batches are 0.1 s apart (0 … 2.9 s): a 1 s period returns the free heap at the batches of
// 1.0 and 2.0 s, a 0.4 s period at 0.4, 0.8, … 2.8 s (7 times), a period of 0 never.
TEST(TerrainPipeline, TheFreeHeapIsReturnedOncePerReleasePeriodOfLogTime) {
  for (const auto& [period_ns, expected] : {std::pair<std::int64_t, std::size_t>{1'000'000'000, 2},
                                            {400'000'000, 7}, {0, 0}}) {
    ScriptedSource source(std::vector<Kind>(30, Kind::kGround));
    PipelineConfig config;
    config.release_period_ns = period_ns;
    TerrainPipeline pipeline(source, config);
    EXPECT_EQ(pipeline.run().heap_releases, expected) << period_ns;
  }
}

TEST(TerrainPipeline, LiveInputDropsTheOldestWhenTheTerrainStageLags) {
  // The consumer holds the first report until the source has read everything: the terrain
  // stage stalls behind the full report queue, and the live queue must drop instead of
  // stalling the source.
  constexpr std::size_t kBatches = 300;
  ScriptedSource source(std::vector<Kind>(kBatches, Kind::kEmpty));
  PipelineConfig config;
  config.mode = SourceMode::kLive;
  config.live_queue_capacity = 3;
  TerrainPipeline pipeline(source, config);
  std::size_t reports = 0;
  std::size_t last_index = 0;
  bool in_order = true;
  const PipelineTotals totals = pipeline.run([&](const BatchReport& r) {
    if (reports == 0) {
      while (source.reads_.load() < kBatches) std::this_thread::yield();
    }
    in_order = in_order && (reports == 0 || r.index > last_index);
    last_index = r.index;
    ++reports;
  });
  EXPECT_EQ(source.reads_.load(), kBatches);  // the source never stalled
  EXPECT_GT(totals.batches_dropped, 0U);
  EXPECT_EQ(reports + totals.batches_dropped, kBatches);  // every batch is processed or counted
  EXPECT_TRUE(in_order);
  EXPECT_EQ(last_index, kBatches - 1);  // the newest batch survives
}

TEST(TerrainPipeline, EmptyAndOutOfWindowBatchesAreReportedAndProcessingGoesOn) {
  ScriptedSource source({Kind::kGround, Kind::kEmpty, Kind::kFarAway, Kind::kGround});
  TerrainPipeline pipeline(source, PipelineConfig{});
  std::vector<BatchReport> reports;
  pipeline.run([&](const BatchReport& r) { reports.push_back(r); });
  ASSERT_EQ(reports.size(), 4U);
  EXPECT_GT(reports[0].registration.counters.new_voxels, 0U);
  EXPECT_EQ(reports[1].registration.points_sensed, 0U);
  EXPECT_EQ(reports[1].registration.counters.new_voxels, 0U);
  EXPECT_EQ(reports[2].registration.counters.points_outside, reports[2].registration.points_sensed);  // 5 km away: outside the window
  EXPECT_EQ(reports[2].registration.counters.new_voxels, 0U);
  EXPECT_GT(reports[3].registration.counters.new_voxels, 0U);  // and the next batch maps again
  EXPECT_GT(reports[0].terrain.ground, 0U);
}

TEST(TerrainPipeline, ACorruptImageFileIsReportedAndTheDriveStillMaps) {
  test::KittiFixture fixture(3);
  for (int i = 0; i < 3; ++i) {
    fixture.write_points(i, {{4.0F, 0.0F, -1.7F, 0.3F}, {4.0F, 0.5F, -1.7F, 0.3F}, {6.0F, -0.5F, 0.5F, 0.6F}});
    const auto png = fixture.drive() / "image_02" / "data" / test::KittiFixture::name(i, ".png");
    if (i == 1) {
      test::KittiFixture::write(png, "\x89PNG\r\n\x1a\n but the rest is not a PNG");
    } else {
      ASSERT_TRUE(cv::imwrite(png.string(), cv::Mat(375, 1242, CV_8UC3, cv::Scalar(30, 60, 90))));
    }
  }
  KittiRawReader reader(fixture.drive());
  TerrainPipeline pipeline(reader, PipelineConfig{});
  std::vector<BatchReport> reports;
  pipeline.run([&](const BatchReport& r) { reports.push_back(r); });
  ASSERT_EQ(reports.size(), 3U);
  EXPECT_EQ(reader.diagnostics().count(WarningKind::kUnusableImage), 1U);
  ASSERT_FALSE(reader.diagnostics().messages().empty());
  EXPECT_NE(reader.diagnostics().messages().front().find("0000000001.png"), std::string::npos);
  std::size_t voxels = 0;
  for (const BatchReport& r : reports) voxels += r.registration.counters.new_voxels;
  EXPECT_GT(voxels, 0U);
}

TEST(TerrainPipeline, TheTextureStagePaintsWhatTheCamerasSawAndReportsInOrder) {
  sim::SimConfig config;
  config.duration_s = 2.0;
  sim::SimSource source(config);
  PipelineConfig pipeline_config;
  std::thread::id painter_thread;
  pipeline_config.make_painter = [&painter_thread]() -> std::unique_ptr<TexturePainter> {
    painter_thread = std::this_thread::get_id();
    return std::make_unique<CpuTexturePainter>(1);
  };
  TerrainPipeline pipeline(source, pipeline_config);
  std::vector<BatchReport> reports;
  const PipelineTotals totals = pipeline.run([&](const BatchReport& r) { reports.push_back(r); });
  ASSERT_EQ(reports.size(), 20U);
  EXPECT_NE(painter_thread, std::this_thread::get_id());  // made on the texture thread
  EXPECT_EQ(totals.painter, "cpu");
  std::size_t jobs = 0, made = 0, painted = 0;
  for (std::size_t i = 0; i < reports.size(); ++i) {
    EXPECT_EQ(reports[i].index, i);
    jobs += reports[i].texture.jobs;
    made += reports[i].terrain.texture_jobs;
    painted += reports[i].texture.texels_painted;
  }
  EXPECT_EQ(jobs, made);  // every job the terrain stage made was painted
  EXPECT_GT(pipeline.tdb().size(), 0U);
  EXPECT_EQ(reports.back().texture.tdb_textures, pipeline.tdb().size());
  std::size_t observed = 0;
  for (const auto& [key, texture] : pipeline.tdb().textures()) {
    EXPECT_NE(pipeline.terrain().mdb().find(key), nullptr);  // a texture belongs to a node
    for (const std::uint32_t t : texture.texels) observed += texel_quality(t) > 0 ? 1U : 0U;
  }
  EXPECT_GT(observed, 100000U);
  EXPECT_GE(painted, observed);
}

// A viewer that applies every batch's delta ends with what the stages hold: the same voxels,
// the latest mesh of every node and every texture as the texture stage left it.
TEST(TerrainPipeline, DeltasReplayedInOrderRebuildTheFinalTerrain) {
  sim::SimConfig config;
  config.duration_s = 2.0;
  sim::SimSource source(config);
  PipelineConfig pipeline_config;
  pipeline_config.deltas = true;
  pipeline_config.make_painter = [] { return std::make_unique<CpuTexturePainter>(1); };
  TerrainPipeline pipeline(source, pipeline_config);
  std::size_t nonground = 0, ground = 0, new_voxels = 0;
  std::map<std::pair<int, int>, NodeMesh> meshes;
  std::map<std::pair<int, int>, TextureUpdate> textures;
  std::size_t with_images = 0;
  pipeline.run([&](const BatchReport& r) {
    ASSERT_NE(r.delta, nullptr);
    EXPECT_EQ(r.delta->batch_index, r.index);
    EXPECT_EQ(r.delta->T_world_lidar.has_value(), !r.registration.rejected);
    nonground += r.delta->nonground.size();
    ground += r.delta->ground_voxels;
    new_voxels += r.registration.counters.new_voxels;
    for (const NodeMesh& m : r.delta->meshes) meshes.insert_or_assign({m.key.x, m.key.y}, m);
    for (const TextureUpdate& t : r.delta->textures) textures.insert_or_assign({t.key.x, t.key.y}, t);
    with_images += r.delta->images.empty() ? 0U : 1U;
  });
  EXPECT_EQ(nonground + ground, new_voxels);  // every registered voxel, once
  EXPECT_EQ(nonground, pipeline.terrain().pdb().size());
  EXPECT_GT(with_images, 0U);
  const GroundMesh& mdb = pipeline.terrain().mdb();
  ASSERT_EQ(meshes.size(), mdb.nodes().size());
  for (const auto& [key, node] : mdb.nodes()) {
    const NodeMesh expected = mdb.build_mesh(key);
    const NodeMesh& got = meshes.at({key.x, key.y});
    ASSERT_EQ(got.positions_m.size(), expected.positions_m.size()) << key.x << "," << key.y;
    EXPECT_TRUE(got.indices == expected.indices);
    EXPECT_TRUE(got.positions_m == expected.positions_m);  // border strips included
    EXPECT_TRUE(got.colors == expected.colors);
  }
  std::size_t painted = 0;  // a texture made for a job that painted nothing is still blank
  for (const auto& [key, texture] : pipeline.tdb().textures()) {
    if (texture.revision == 0) continue;
    ++painted;
    const TextureUpdate& got = textures.at({key.x, key.y});
    EXPECT_EQ(got.revision, texture.revision);
    EXPECT_TRUE(*got.texels == texture.texels);
  }
  EXPECT_EQ(textures.size(), painted);
  EXPECT_GT(painted, 0U);
}

TEST(TerrainPipeline, APainterThatCannotBeMadeIsAnErrorForTheCaller) {
  ScriptedSource source(std::vector<Kind>(5, Kind::kGround));
  PipelineConfig config;
  config.make_painter = []() -> std::unique_ptr<TexturePainter> { throw Error("no painter here"); };
  TerrainPipeline pipeline(source, config);
  EXPECT_THROW(pipeline.run(), Error);
}

TEST(TerrainPipeline, ASourceErrorReachesTheCallerAfterTheBatchesBeforeIt) {
  ScriptedSource source(std::vector<Kind>(10, Kind::kGround));
  source.throw_at_ = 4;
  TerrainPipeline pipeline(source, PipelineConfig{});
  std::size_t reports = 0;
  EXPECT_THROW(pipeline.run([&](const BatchReport&) { ++reports; }), IoError);
  EXPECT_EQ(reports, 4U);
}

TEST(TerrainPipeline, StopEndsARunEarly) {
  ScriptedSource source(std::vector<Kind>(200, Kind::kEmpty));
  TerrainPipeline pipeline(source, PipelineConfig{});
  std::size_t reports = 0;
  pipeline.run([&](const BatchReport&) {
    if (++reports == 5) pipeline.stop();
  });
  EXPECT_GE(reports, 5U);
  EXPECT_LT(reports, 200U);
}


// One grid setting reaches every stage (flag map, segmentation, MDB, pager) and the map file;
// a continued map keeps its own grid and refuses another.
TEST(TerrainPipeline, TheGridReachesEveryStageAndStaysWithTheMap) {
  const std::filesystem::path map =
      std::filesystem::temp_directory_path() / ("terrascope_grid_" + std::to_string(::getpid()) + ".terrain");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(map.string() + suffix);
  ScriptedSource source(std::vector<Kind>(3, Kind::kGround));
  PipelineConfig config;
  config.grid = GridConfig{.voxel_size_m = 0.2};
  config.store = StoreConfig{.path = map};
  std::optional<BatchReport> first;
  {
    TerrainPipeline pipeline(source, config);
    pipeline.run([&](const BatchReport& r) {
      if (!first) first = r;
    });
    EXPECT_EQ(pipeline.registration().flag_map().config().voxel_size_m, 0.2);
    EXPECT_EQ(pipeline.terrain().config().segmentation.voxel_size_m, 0.2);
    EXPECT_EQ(pipeline.terrain().config().mesh.cell_size_m, 0.2);
  }
  // The first batch opens one voxel per 0.2 m cube its points fall in, worked out here from its
  // pose (Eq. 1) and the key ⌊p / μ⌋.
  ASSERT_TRUE(first && first->registration.T_world_lidar);
  std::set<std::tuple<long, long, long>> keys;
  for (const LidarPoint& p : source.read(0).lidar.points) {
    const Eigen::Vector3d w = *first->registration.T_world_lidar * Eigen::Vector3d(p.x_m, p.y_m, p.z_m);
    keys.emplace(std::lround(std::floor(w.x() / 0.2)), std::lround(std::floor(w.y() / 0.2)),
                 std::lround(std::floor(w.z() / 0.2)));
  }
  EXPECT_EQ(first->registration.counters.new_voxels, keys.size());
  {
    const MapStore store(map, MapOpen::kView);
    EXPECT_EQ(store.meta("voxel_size_m"), "0.2");
    EXPECT_EQ(store.meta("cell_size_m"), "0.2");
  }
  // Continued without a grid: the map's. With another: refused, naming both.
  PipelineConfig again;
  again.store = StoreConfig{.path = map};
  {
    TerrainPipeline pipeline(source, again);
    EXPECT_EQ(pipeline.terrain().config().mesh.cell_size_m, 0.2);
    EXPECT_EQ(pipeline.registration().flag_map().config().voxel_size_m, 0.2);
  }
  again.grid = GridConfig{};
  try {
    TerrainPipeline pipeline(source, again);
    ADD_FAILURE() << "a map continued with another grid";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("the map was made with 0.2 m voxels, not 0.1 m"), std::string::npos) << e.what();
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(map.string() + suffix);
}

}  // namespace
}  // namespace terrascope
