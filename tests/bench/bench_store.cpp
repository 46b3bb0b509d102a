// The terrain store: reading the 3 × 3 nodes around a position (latest state and as it was at
// a time), and the node-texture codecs. TERRASCOPE_BENCH_MAP names the map to read (e.g. one
// of a 10-minute drive: terrascope-cli build --sim 600 --map ten.terrain); without it a 15 s
// simulator map is built first.

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include <benchmark/benchmark.h>

#include "core/store/map_store.hpp"
#include "sim/drives.hpp"
#include "core/store/store_codec.hpp"
#include "core/store/terrain_at_time.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
#include "core/terrain/texture_painter_cpu.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

const fs::path& bench_map() {
  static const fs::path path = [] {
    if (const char* env = std::getenv("TERRASCOPE_BENCH_MAP")) return fs::path(env);
    const fs::path p = fs::temp_directory_path() / ("terrascope_bench_" + std::to_string(::getpid()) + ".terrain");
    sim::SimSource source(*sim::standard_drive("default", 1, 15.0));
    PipelineConfig config;
    config.store = StoreConfig{.path = p};
    config.make_painter = [] { return std::make_unique<CpuTexturePainter>(); };
    TerrainPipeline(source, config).run();
    return p;
  }();
  return path;
}

const MapStore& store() {
  static const MapStore s(bench_map(), MapOpen::kView);
  return s;
}

// 16 positions spread over the drive, with their times.
const std::vector<BatchPose>& positions() {
  static const std::vector<BatchPose> p = [] {
    std::vector<BatchPose> all = store().trajectory();
    std::erase_if(all, [](const BatchPose& b) { return !b.T_world_lidar; });
    std::vector<BatchPose> out;
    for (std::size_t i = 0; i < 16 && !all.empty(); ++i) out.push_back(all[(all.size() - 1) * i / 15]);
    return out;
  }();
  return p;
}

void region_query(benchmark::State& state, bool at_time) {
  const auto& where = positions();
  std::size_t i = 0, voxels = 0, textures = 0, queries = 0;
  for (auto _ : state) {
    const BatchPose& p = where[i++ % where.size()];
    const Eigen::Vector3d t = p.T_world_lidar->translation();
    const std::vector<NodeKey> region = region_around(t.x(), t.y(), 1);
    const TerrainState s = terrain_at(store(), region, at_time ? p.stamp_ns : INT64_MAX);
    voxels += s.nonground.size() + s.ground_voxels;
    textures += s.tdb.size();
    ++queries;
    benchmark::DoNotOptimize(s.mdb.nodes().size());
  }
  state.counters["voxels"] = static_cast<double>(voxels) / static_cast<double>(queries);
  state.counters["textures"] = static_cast<double>(textures) / static_cast<double>(queries);
}

void BM_Load3x3(benchmark::State& state) { region_query(state, false); }
void BM_TerrainAtT3x3(benchmark::State& state) { region_query(state, true); }
BENCHMARK(BM_Load3x3)->Name("store/load_3x3_latest")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TerrainAtT3x3)->Name("store/terrain_at_t_3x3")->Unit(benchmark::kMillisecond);

// The latest textures with the most observed texels (up to 8).
const std::vector<std::vector<std::uint32_t>>& textures() {
  static const std::vector<std::vector<std::uint32_t>> t = [] {
    std::vector<std::pair<std::size_t, std::vector<std::uint32_t>>> all;
    for (const NodeKey& k : store().node_keys()) {
      if (auto s = store().texture(k)) {
        NodeTexture n(k);
        n.texels = s->texels;
        all.emplace_back(observed_texels(n), std::move(s->texels));
      }
    }
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<std::vector<std::uint32_t>> out;
    for (std::size_t i = 0; i < std::min<std::size_t>(8, all.size()); ++i) out.push_back(std::move(all[i].second));
    return out;
  }();
  return t;
}

void codec(benchmark::State& state, TextureCodec c, bool decode) {
  const auto& ts = textures();
  if (ts.empty()) {
    state.SkipWithError("the map holds no texture");
    return;
  }
  std::vector<Blob> blobs;
  std::size_t bytes = 0;
  for (const auto& t : ts) bytes += blobs.emplace_back(encode_texture(t, c)).size();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % ts.size();
    if (decode) {
      benchmark::DoNotOptimize(decode_texture(blobs[k], c, "bench").data());
    } else {
      benchmark::DoNotOptimize(encode_texture(ts[k], c).data());
    }
  }
  state.counters["compressed_%"] = 100.0 * static_cast<double>(bytes) / static_cast<double>(ts.size() * kTextureBytes);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(kTextureBytes));
}

void BM_EncodeZstd(benchmark::State& s) { codec(s, TextureCodec::kZstd, false); }
void BM_DecodeZstd(benchmark::State& s) { codec(s, TextureCodec::kZstd, true); }
void BM_EncodePng(benchmark::State& s) { codec(s, TextureCodec::kPng, false); }
void BM_DecodePng(benchmark::State& s) { codec(s, TextureCodec::kPng, true); }
BENCHMARK(BM_EncodeZstd)->Name("store/texture_encode/zstd")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DecodeZstd)->Name("store/texture_decode/zstd")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng)->Name("store/texture_encode/png")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DecodePng)->Name("store/texture_decode/png")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace terrascope
