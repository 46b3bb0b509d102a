// The terrain store: what is written reads back, versions, the time index, and every kind of
// bad file gives a clear StoreError without losing what was stored.

#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <span>

#include <tuple>

#include <gtest/gtest.h>

#include "core/store/map_grid.hpp"
#include "core/store/map_store.hpp"
#include "core/store/store_codec.hpp"
#include "core/store/terrain_at_time.hpp"
#include "tests/support/memory_cap.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kSecond = 1'000'000'000;

fs::path temp_map(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("terrascope_store_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(p.string() + suffix);
  return p;
}

ColoredVoxel voxel(int x, int y, int z, std::int64_t stamp, VoxelClass cls, std::uint8_t shade = 0) {
  ColoredVoxel v;
  v.key = {x, y, z};
  v.x_m = static_cast<float>(x) * 0.1F + 0.03F;
  v.y_m = static_cast<float>(y) * 0.1F + 0.07F;
  v.z_m = static_cast<float>(z) * 0.1F + 0.01F;
  v.intensity = 0.25F * static_cast<float>(x % 4);
  v.stamp_ns = stamp;
  v.r = shade, v.g = static_cast<std::uint8_t>(shade + 1), v.b = static_cast<std::uint8_t>(shade + 2);
  v.color_quality = shade == 0 ? 0 : 200;
  v.cls = cls;
  return v;
}

void expect_same(const ColoredVoxel& a, const ColoredVoxel& b) {
  EXPECT_EQ(a.key, b.key);
  EXPECT_EQ(a.x_m, b.x_m);
  EXPECT_EQ(a.y_m, b.y_m);
  EXPECT_EQ(a.z_m, b.z_m);
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.stamp_ns, b.stamp_ns);
  EXPECT_EQ(a.r, b.r);
  EXPECT_EQ(a.color_quality, b.color_quality);
  EXPECT_EQ(a.cls, b.cls);
}

// A batch at t seconds with voxels in nodes (0, 0) and (1, 0) (x 130 is in node 1).
StoreBatch batch(std::int64_t index, double t_s, int z0) {
  StoreBatch b;
  b.index = index;
  b.stamp_ns = static_cast<std::int64_t>(t_s * 1e9);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(10.0 * t_s, 2.0, 1.5);
  b.T_world_lidar = T;
  b.voxels = {voxel(5, 6, z0, b.stamp_ns, VoxelClass::kGround, 40), voxel(130, 7, z0 + 1, b.stamp_ns + 1000, VoxelClass::kNonground),
              voxel(6, 6, z0, b.stamp_ns + 2000, VoxelClass::kGround, 90)};
  return b;
}

std::vector<std::uint32_t> texture_with(std::uint32_t value, int texels) {
  std::vector<std::uint32_t> t(kTextureTexels, 0U);
  for (int i = 0; i < texels; ++i) t[static_cast<std::size_t>(i) * 7] = value + static_cast<std::uint32_t>(i % 13);
  return t;
}

TEST(StoreCodec, VoxelsAndTexturesRoundTripAndDamageIsAParseError) {
  std::vector<ColoredVoxel> voxels;
  for (int i = 0; i < 500; ++i) voxels.push_back(voxel(i, -i, i % 7 - 3, 1000 + i, i % 3 ? VoxelClass::kGround : VoxelClass::kNonground, static_cast<std::uint8_t>(i)));
  const Blob blob = encode_voxels(voxels);
  EXPECT_LT(blob.size(), voxels.size() * kVoxelRecordBytes);
  const std::vector<ColoredVoxel> back = decode_voxels(blob, 500, "test");
  ASSERT_EQ(back.size(), voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) expect_same(back[i], voxels[i]);

  std::mt19937 rng(3);
  std::vector<std::uint32_t> texels(kTextureTexels, 0U);
  for (std::size_t i = 0; i < texels.size() / 2; ++i) texels[i] = pack_texel(static_cast<std::uint8_t>(1 + rng() % 255), static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(i), 77);
  for (TextureCodec codec : {TextureCodec::kZstd, TextureCodec::kPng}) {
    const Blob t = encode_texture(texels, codec);
    EXPECT_EQ(decode_texture(t, codec, "test"), texels) << codec_name(codec);
    Blob damaged(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2));
    EXPECT_THROW(decode_texture(damaged, codec, "test"), ParseError) << codec_name(codec);
  }
  Blob damaged(blob.begin(), blob.begin() + 10);
  EXPECT_THROW(decode_voxels(damaged, 500, "test"), ParseError);
  EXPECT_THROW(decode_voxels(blob, 499, "test"), ParseError);  // a row that says one voxel fewer
  EXPECT_THROW(decode_voxels(blob, -1, "test"), ParseError);
}

// A zstd frame by the format's specification (RFC 8878 §3.1.1): magic, a header descriptor
// with an 8-byte content size and the single-segment flag, the content size `claimed`, and one
// last raw block of `payload` bytes: 16 bytes and the payload.
Blob zstd_frame_claiming(std::uint64_t claimed, std::size_t payload) {
  Blob b{0x28, 0xB5, 0x2F, 0xFD, 0xE0};
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(claimed >> (8 * i)));
  const std::uint32_t block = 1U | (0U << 1) | static_cast<std::uint32_t>(payload) << 3;  // last, raw, size
  for (int i = 0; i < 3; ++i) b.push_back(static_cast<std::uint8_t>(block >> (8 * i)));
  b.insert(b.end(), payload, 0x41);
  return b;
}

// CRC-32 as PNG chunks use it (ISO 3309, reflected polynomial 0xEDB88320), bit by bit.
std::uint32_t crc32_of(std::span<const std::uint8_t> bytes) {
  std::uint32_t c = 0xFFFFFFFFU;
  for (const std::uint8_t b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320U & (0U - (c & 1U)));
  }
  return c ^ 0xFFFFFFFFU;
}

// A 45-byte voxel blob whose frame claims 4 GiB is refused from its header, with the memory it
// had: in a child capped at 512 MB more, the decode throws ParseError naming the claim, never
// std::bad_alloc. So are node colors and a texture that claim more than they hold, and a PNG
// texture whose header claims 60000 × 60000.
TEST(StoreCodec, ABlobThatClaimsGigabytesIsRefusedBeforeAllocating) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves more address space than the cap allows";
#endif
  const Blob bomb = zstd_frame_claiming(std::uint64_t{1} << 32, 29);
  ASSERT_EQ(bomb.size(), 45U);
  auto refused = [](const std::function<void()>& decode, const std::string& words) {
    return with_memory_cap([&] {
      try {
        decode();
      } catch (const ParseError& e) {
        return std::string(e.what()).find(words) != std::string::npos ? 0 : 2;
      }
      return 1;
    });
  };
  EXPECT_EQ(refused([&] { decode_voxels(bomb, 12, "block"); }, "block: the compressed block claims 4294967296 bytes"), 0);
  EXPECT_EQ(refused([&] { decode_voxels(bomb, kMaxVoxelsPerBlock + 1, "block"); }, "block: a block of"), 0);
  GroundNode node(NodeKey{0, 0});
  EXPECT_EQ(refused([&] { decode_node_colors(bomb, node, "colors"); }, "colors: the compressed block claims"), 0);
  EXPECT_EQ(refused([&] { decode_texture(bomb, TextureCodec::kZstd, "texture"); }, "texture: the compressed block claims"), 0);
  // A real PNG texture with its IHDR saying 30000 × 30000 (3.6 GB of RGBA, under OpenCV's own
  // pixel limit), its chunk CRC made good again so that only the size is wrong.
  Blob png = encode_texture(std::vector<std::uint32_t>(kTextureTexels, 0U), TextureCodec::kPng);
  for (std::size_t at : {16U, 20U}) png[at] = 0, png[at + 1] = 0, png[at + 2] = 0x75, png[at + 3] = 0x30;
  const std::uint32_t crc = crc32_of(std::span(png).subspan(12, 17));  // "IHDR" and its 13 bytes
  for (int i = 0; i < 4; ++i) png[29 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
  EXPECT_EQ(refused([&] { decode_texture(png, TextureCodec::kPng, "png"); }, "png: not a 512 x 512 PNG (by its header)"), 0);
}

// The same bomb in a map file: `verify` reports the block (naming the node and the claim) and
// goes on, within the memory cap; the other node's voxels still read.
TEST(MapStore, VerifyReportsABlobBombWithinItsMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves more address space than the cap allows";
#endif
  const fs::path path = temp_map("bomb.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    store.write(batch(0, 1.0, 10));
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "UPDATE voxel_blocks SET data = ? WHERE node_x = 0", -1, &st, nullptr), SQLITE_OK);
    const Blob bomb = zstd_frame_claiming(std::uint64_t{1} << 32, 29);
    sqlite3_bind_blob(st, 1, bomb.data(), static_cast<int>(bomb.size()), SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(st), SQLITE_DONE);
    sqlite3_finalize(st);
    sqlite3_close(db);
  }
  const int rc = with_memory_cap([&] {
    const VerifyReport r = MapStore(path, MapOpen::kView).verify();
    bool named = false;
    for (const std::string& p : r.problems) {
      named = named || (p.find("voxels of node (0, 0)") != std::string::npos &&
                        p.find("claims 4294967296 bytes") != std::string::npos);
    }
    if (!named) return 1;
    return MapStore(path, MapOpen::kView).voxels({1, 0}).size() == 1 ? 0 : 2;
  });
  EXPECT_EQ(rc, 0) << "1: verify did not name the block, 2: node (1, 0) did not read, 98: out of memory";
}

TEST(MapStore, WhatIsWrittenReadsBackByNodeAndTime) {
  const fs::path path = temp_map("roundtrip.terrain");
  const StoreBatch b0 = batch(0, 1.0, 10), b1 = batch(1, 2.0, 20);
  {
    MapStore store(path, MapOpen::kWrite);
    store.set_anchor({48.1, 11.5, 520.25});
    store.begin_session("unit test");
    store.write(b0);
    store.write(b1);
  }
  const MapStore store(path, MapOpen::kView);
  ASSERT_TRUE(store.anchor());
  EXPECT_EQ(store.anchor()->lat_deg, 48.1);
  EXPECT_EQ(store.anchor()->alt_m, 520.25);
  EXPECT_EQ(store.next_batch_index(), 2);
  EXPECT_EQ(store.node_keys(), (std::vector<NodeKey>{{0, 0}, {1, 0}}));
  EXPECT_EQ(store.ground_node_keys(), (std::vector<NodeKey>{{0, 0}}));

  const std::vector<ColoredVoxel> node0 = store.voxels({0, 0});
  ASSERT_EQ(node0.size(), 4U);  // two ground voxels per batch, in registration order
  expect_same(node0[0], b0.voxels[0]);
  expect_same(node0[1], b0.voxels[2]);
  expect_same(node0[2], b1.voxels[0]);
  expect_same(node0[3], b1.voxels[2]);
  // At t = 2 s exactly, batch 1's first voxel (stamped 2 s) is there, its third (2 s + 2 µs) not.
  EXPECT_EQ(store.voxels({0, 0}, b1.stamp_ns).size(), 3U);
  EXPECT_EQ(store.voxels({0, 0}, b1.stamp_ns - 1).size(), 2U);
  EXPECT_TRUE(store.voxels({0, 0}, 0).empty());

  const std::vector<BatchPose> trajectory = store.trajectory();
  ASSERT_EQ(trajectory.size(), 2U);
  EXPECT_NEAR(trajectory[1].T_world_lidar->translation().x(), 20.0, 1e-12);
  ASSERT_TRUE(store.batch_at(b1.stamp_ns - 1));
  EXPECT_EQ(store.batch_at(b1.stamp_ns - 1)->index, 0);
  EXPECT_FALSE(store.batch_at(b0.stamp_ns - 1));

  // Merging a node's blocks (as when it leaves memory) changes nothing that reads back.
  {
    MapStore writer(path, MapOpen::kWrite);
    StoreBatch b2;
    b2.index = 2;
    b2.stamp_ns = 3 * kSecond;
    b2.compact = {{0, 0}};
    writer.write(b2);
  }
  const std::vector<ColoredVoxel> merged = store.voxels({0, 0});
  ASSERT_EQ(merged.size(), node0.size());
  for (std::size_t i = 0; i < merged.size(); ++i) expect_same(merged[i], node0[i]);
  EXPECT_EQ(store.voxels({0, 0}, b1.stamp_ns).size(), 3U);
  EXPECT_EQ(store.ground_node_keys(), (std::vector<NodeKey>{{0, 0}}));

  const MapInfo info = store.info();
  EXPECT_EQ(info.batches, 3);
  EXPECT_EQ(info.voxels, 6);
  EXPECT_EQ(info.ground_voxels, 4);
  EXPECT_EQ(info.nodes, 2);
  EXPECT_NEAR(info.path_length_m, 10.0, 1e-9);  // (10, 2, 1.5) → (20, 2, 1.5)
  EXPECT_TRUE(store.verify().ok());
}

TEST(MapStore, TextureVersionsAreKeptAtTheConfiguredRateAndReadByTime) {
  const fs::path path = temp_map("versions.terrain");
  {
    MapStore store(path, MapOpen::kWrite, MapWriteConfig{.texture_version_period_ns = kSecond});
    store.set_meta("textures", "on");
    store.begin_session("unit test");
    StoreBatch b = batch(0, 10.0, 0);
    b.new_nodes = {{0, 0}};  // gets a blank texture row now
    store.write(b);
    // Paints at 10.2 s and 10.6 s (one version: it began < 1 s before), then 11.5 s (a new one).
    std::int64_t index = 1;
    for (const auto& [t_s, value] : {std::pair{10.2, 100U}, std::pair{10.6, 200U}, std::pair{11.5, 300U}}) {
      StoreBatch p;
      p.index = index++;
      p.stamp_ns = static_cast<std::int64_t>(t_s * 1e9);
      p.textures.push_back({{0, 0}, p.stamp_ns, value, std::make_shared<const std::vector<std::uint32_t>>(texture_with(value, 1000))});
      store.write(p);
    }
  }
  const MapStore store(path, MapOpen::kView);
  const MapInfo info = store.info();
  EXPECT_EQ(info.textures, 1);
  EXPECT_EQ(info.texture_versions, 2);  // [10.0 s: blank → 10.6 s paint], [11.5 s]
  EXPECT_GT(info.older_texture_bytes, 0);
  EXPECT_FALSE(store.texture({0, 0}, static_cast<std::int64_t>(9.9e9)));
  // At 11 s the newest version stamped by then is the one updated at 10.6 s (revision 200).
  const auto at11 = store.texture({0, 0}, 11 * kSecond);
  ASSERT_TRUE(at11);
  EXPECT_EQ(at11->revision, 200U);
  EXPECT_EQ(at11->texels, texture_with(200U, 1000));
  EXPECT_EQ(store.texture({0, 0})->revision, 300U);
  EXPECT_TRUE(store.verify().ok());

  // terrain_at() puts the same versions and the voxels of t together.
  const std::vector<NodeKey> region = region_around(0.5, 0.6, 1);
  ASSERT_EQ(region.size(), 9U);
  const TerrainState at = terrain_at(store, region, 11 * kSecond);
  ASSERT_NE(at.tdb.find({0, 0}), nullptr);
  EXPECT_EQ(at.tdb.find({0, 0})->revision, 200U);
  EXPECT_EQ(at.ground_voxels, 2U);
  EXPECT_EQ(at.nonground.size(), 1U);
  ASSERT_NE(at.mdb.find({0, 0}), nullptr);
  EXPECT_EQ(at.mdb.height({5, 6}), 0.01F);
}

TEST(MapStore, VerifyFindsDuplicateKeysAndMissingTextures) {
  const fs::path path = temp_map("bad_invariants.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    store.set_meta("textures", "on");
    store.begin_session("unit test");
    store.write(batch(0, 1.0, 10));
    store.write(batch(1, 2.0, 10));  // the same keys again: what a lost flag-map bit does
  }
  const VerifyReport r = MapStore(path, MapOpen::kView).verify();
  ASSERT_FALSE(r.ok());
  bool duplicates = false, textures = false;
  for (const std::string& p : r.problems) {
    duplicates = duplicates || p.find("duplicate voxel keys") != std::string::npos;
    textures = textures || p.find("have no texture") != std::string::npos;
  }
  EXPECT_TRUE(duplicates);
  EXPECT_TRUE(textures);  // node (0, 0) has ground but no texture row
}

void expect_store_error(const fs::path& path, MapOpen mode, const std::string& words) {
  try {
    MapStore store(path, mode);
    store.verify();
    FAIL() << "no error for " << path;
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(MapStore, BadFilesGiveClearErrors) {
  const fs::path text = temp_map("text.terrain");
  std::ofstream(text) << "this is not a map\n";
  expect_store_error(text, MapOpen::kView, "not a Terrascope map");
  expect_store_error(text, MapOpen::kWrite, "not a Terrascope map");
  EXPECT_EQ(fs::file_size(text), 18U);  // a write open did not touch it

  const fs::path other = temp_map("other.sqlite");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
    sqlite3_exec(db, "CREATE TABLE t(x)", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  expect_store_error(other, MapOpen::kWrite, "not a Terrascope map");

  const fs::path future = temp_map("future.terrain");
  { MapStore(future, MapOpen::kWrite).begin_session("unit test"); }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(future.c_str(), &db), SQLITE_OK);
    sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  expect_store_error(future, MapOpen::kView, "newer than this Terrascope reads");
  expect_store_error(future, MapOpen::kWrite, "newer than this Terrascope reads");

  expect_store_error(temp_map("missing.terrain"), MapOpen::kView, "no such map file");
}

// (batch, voxel count) of each of a node's voxel blocks, oldest first, read with SQLite itself.
std::vector<std::pair<std::int64_t, std::int64_t>> blocks_of(const fs::path& path, NodeKey key) {
  sqlite3* db = nullptr;
  std::vector<std::pair<std::int64_t, std::int64_t>> out;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) return out;
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT batch, count FROM voxel_blocks WHERE node_x = ? AND node_y = ? ORDER BY batch", -1, &s,
                     nullptr);
  sqlite3_bind_int(s, 1, key.x);
  sqlite3_bind_int(s, 2, key.y);
  while (sqlite3_step(s) == SQLITE_ROW) out.emplace_back(sqlite3_column_int64(s, 0), sqlite3_column_int64(s, 1));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

// Merges wait in the writer's queue and take one write each (a zero budget); a node that came
// back before its merge ran keeps its newer blocks apart, so a read cut at the batch it was
// read back after still finds every older voxel; the final flush does what is left; a node that
// leaves again merges its new blocks, and older ones only while they are no larger than what is
// merged so far (sizes 8, 2, 2 → 8, 4; then 8, 4, 2, 2 → 16).
TEST(MapStore, MergesAreSpreadOverWritesAndMergeNewBlocksFirst) {
  using Blocks = std::vector<std::pair<std::int64_t, std::int64_t>>;
  const fs::path path = temp_map("spread.terrain");
  const NodeKey a{0, 0}, b{1, 0}, c{2, 0};
  MapStore store(path, MapOpen::kWrite, MapWriteConfig{.compaction_budget_ms = 0.0});
  store.begin_session("unit test");
  std::vector<ColoredVoxel> written_b;
  int next = 0;  // distinct voxel keys: x in 0–127 is node a, 128–255 b, 256– c
  auto write = [&](std::int64_t index, std::vector<NodeKey> into, std::vector<NodeKey> compact, bool is_batch = true) {
    StoreBatch batch;
    batch.index = index;
    batch.is_batch = is_batch;
    batch.stamp_ns = index * kSecond;
    for (const NodeKey& k : into) {
      for (int i = 0; i < 2; ++i, ++next) {
        batch.voxels.push_back(voxel(128 * k.x + next % 100, 3, 0, batch.stamp_ns + next, VoxelClass::kNonground));
        if (k == b) written_b.push_back(batch.voxels.back());
      }
    }
    batch.compact = std::move(compact);
    store.write(batch);
  };
  for (std::int64_t i = 0; i < 3; ++i) write(i, {a, b, c}, {});
  write(3, {a, b, c}, {a, b, c});  // all three leave memory
  EXPECT_EQ(blocks_of(path, a), (Blocks{{3, 8}}));
  EXPECT_EQ(blocks_of(path, b), (Blocks{{0, 2}, {1, 2}, {2, 2}, {3, 2}}));
  EXPECT_EQ(store.compactions_queued(), 2U);

  write(4, {b}, {});  // b is back (read after batch 3) before its merge ran
  EXPECT_EQ(blocks_of(path, b), (Blocks{{3, 8}, {4, 2}}));
  EXPECT_EQ(store.voxels(b, INT64_MAX, 3).size(), 8U);
  EXPECT_EQ(blocks_of(path, c), (Blocks{{0, 2}, {1, 2}, {2, 2}, {3, 2}}));

  write(5, {b}, {b});  // b leaves again; c's merge, queued first, goes first
  EXPECT_EQ(blocks_of(path, c), (Blocks{{3, 8}}));
  EXPECT_EQ(blocks_of(path, b), (Blocks{{3, 8}, {4, 2}, {5, 2}}));
  EXPECT_EQ(store.compactions_queued(), 1U);

  write(6, {}, {}, false);  // the final flush: everything queued
  EXPECT_EQ(blocks_of(path, b), (Blocks{{3, 8}, {5, 4}}));
  EXPECT_EQ(store.compactions_queued(), 0U);

  write(6, {b}, {});
  write(7, {b}, {b});
  EXPECT_EQ(blocks_of(path, b), (Blocks{{7, 16}}));
  const std::vector<ColoredVoxel> read = store.voxels(b);
  ASSERT_EQ(read.size(), written_b.size());
  for (std::size_t i = 0; i < read.size(); ++i) expect_same(read[i], written_b[i]);
  EXPECT_TRUE(store.verify().ok());
}

// A node's blocks merged into one (compaction) still cut exactly at any batch, by the newest
// first-seen time of each batch's voxels (schema 2). A schema-1 map refuses a read-only open,
// migrates on a write open and keeps everything; its batches fall back to their own times.
TEST(MapStore, MergedBlocksCutAtABatchAndASchemaOneMapMigrates) {
  const fs::path path = temp_map("cut.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    for (int b = 0; b < 3; ++b) {
      StoreBatch batch;
      batch.index = b;
      batch.stamp_ns = b * kSecond;  // the voxels are first seen up to 0.5 s after the batch time
      for (int i = 0; i <= b; ++i) batch.voxels.push_back(voxel(10 * b + i, 3, 0, b * kSecond + i * kSecond / 4, VoxelClass::kNonground));
      if (b == 2) batch.compact = {NodeKey{0, 0}};  // merges the node's three blocks into one
      store.write(batch);
    }
  }
  {
    const MapStore store(path, MapOpen::kView);
    EXPECT_EQ(store.voxels({0, 0}, INT64_MAX, 0).size(), 0U);  // the merged block carries batch 2 only
    EXPECT_EQ(store.last_voxel_ns_through(1), kSecond + kSecond / 4);
    const std::vector<BatchPose> trajectory = store.trajectory();
    ASSERT_EQ(trajectory.size(), 3U);
    const std::vector<NodeKey> region = {{0, 0}};
    EXPECT_EQ(terrain_after(store, region, trajectory[0]).nonground.size(), 1U);
    EXPECT_EQ(terrain_after(store, region, trajectory[1]).nonground.size(), 3U);
    EXPECT_EQ(terrain_after(store, region, trajectory[2]).nonground.size(), 6U);
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "ALTER TABLE batches DROP COLUMN last_voxel_ns; PRAGMA user_version = 1", nullptr, nullptr,
                           nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  expect_store_error(path, MapOpen::kView, "open it once for writing to migrate");
  {
    MapStore store(path, MapOpen::kWrite);
    EXPECT_EQ(store.info().schema_version, kMapSchemaVersion);
    EXPECT_EQ(store.trajectory().size(), 3U);
    EXPECT_EQ(store.last_voxel_ns_through(1), kSecond);  // no voxel times in schema 1: the batch's own
    EXPECT_EQ(store.voxels({0, 0}).size(), 6U);
  }
}

TEST(MapStore, ATruncatedFileIsReportedAndDoesNotCrash) {
  const fs::path path = temp_map("truncated.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    for (int i = 0; i < 40; ++i) {
      StoreBatch b = batch(i, 1.0 + i, 10 + i);
      for (int k = 0; k < 3000; ++k) b.voxels.push_back(voxel(k % 120, k / 120, 100 + i, b.stamp_ns, VoxelClass::kNonground));
      store.write(b);
    }
  }
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  try {
    const MapStore store(path, MapOpen::kView);
    const VerifyReport r = store.verify();
    EXPECT_FALSE(r.ok());
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(MapStore, AReadOnlyFileOpensForViewingAndRefusesWriting) {
  const fs::path path = temp_map("readonly.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    store.write(batch(0, 1.0, 10));
  }
  EXPECT_FALSE(fs::exists(path.string() + "-wal"));  // closed in rollback-journal mode
  fs::permissions(path, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  {
    const MapStore store(path, MapOpen::kView);
    EXPECT_EQ(store.voxels({0, 0}).size(), 2U);
    EXPECT_TRUE(store.verify().ok());
  }
  if (::access(path.c_str(), W_OK) != 0) {  // root may write anyway
    expect_store_error(path, MapOpen::kWrite, "read-only");
  } else if (::geteuid() == 0) {
    // Root writes anything: check the read-only case as an unprivileged user in a child.
    fs::permissions(path.parent_path(), fs::perms::all);
    const pid_t pid = ::fork();
    if (pid == 0) {
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(10);
      if (::access(path.c_str(), W_OK) == 0) ::_exit(11);
      try {
        const MapStore view(path, MapOpen::kView);
        if (view.voxels({0, 0}).size() != 2U || !view.verify().ok()) ::_exit(12);
      } catch (...) {
        ::_exit(13);
      }
      try {
        MapStore write(path, MapOpen::kWrite);
        ::_exit(14);
      } catch (const StoreError& e) {
        ::_exit(std::string(e.what()).find("read-only") == std::string::npos ? 15 : 0);
      }
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << WEXITSTATUS(status);
  }
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write);
}

// A writer killed mid-drive leaves its newest batches in the write-ahead log. A viewer that may
// not write beside the map (the user nobody in a child when the tests run as root; a folder
// without write permission otherwise) sees every one of them through the -shm the writer left;
// with the -shm gone as well it is refused naming the log, never shown without those batches.
TEST(MapStore, AViewerThatMayNotWriteSeesEveryBatchAKilledWriterCommitted) {
  const fs::path path = temp_map("killed.terrain");
  const pid_t writer = ::fork();
  ASSERT_GE(writer, 0);
  if (writer == 0) {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    for (std::int64_t i = 0; i < 5; ++i) store.write(batch(i, 1.0 + static_cast<double>(i), 10 + 3 * static_cast<int>(i)));
    ::_exit(0);  // killed: no close, no checkpoint
  }
  int status = 0;
  ASSERT_EQ(::waitpid(writer, &status, 0), writer);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  ASSERT_GT(fs::file_size(path.string() + "-wal"), 0U);
  ASSERT_TRUE(fs::exists(path.string() + "-shm"));
  const fs::path folder = path.parent_path();
  const bool root = ::geteuid() == 0;
  // The viewer's view, in a child: 0 when it saw all 5 batches (`expect_all`) or was refused
  // naming the write-ahead log (otherwise).
  auto view_as_viewer = [&](bool expect_all) {
    const pid_t child = ::fork();
    if (child == 0) {
      if (root && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(10);
      if (::access(folder.c_str(), W_OK) == 0) ::_exit(11);
      try {
        const MapStore view(path, MapOpen::kView);
        ::_exit(expect_all && view.trajectory().size() == 5U && view.verify().ok() ? 0 : 12);
      } catch (const StoreError& e) {
        const bool named = std::string(e.what()).find("has a write-ahead log of") != std::string::npos;
        ::_exit(!expect_all && named ? 0 : 13);
      } catch (...) {
        ::_exit(14);
      }
    }
    int child_status = 0;
    ::waitpid(child, &child_status, 0);
    return WIFEXITED(child_status) ? WEXITSTATUS(child_status) : 99;
  };
  const auto read_only = fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                         fs::perms::others_read | fs::perms::others_exec;
  fs::permissions(folder, read_only);
  EXPECT_EQ(view_as_viewer(true), 0) << "11: the folder is writable, 12: batches missing, 13/14: an error";
  fs::permissions(folder, fs::perms::owner_all);
  fs::remove(path.string() + "-shm");
  fs::permissions(folder, read_only);
  EXPECT_EQ(view_as_viewer(false), 0) << "12: it opened without the log's batches, 13: another error";
  fs::permissions(folder, fs::perms::owner_all | read_only);
}

// A path with the characters an SQLite URI gives a meaning ("#", "?", "%") names that very file.
TEST(MapStore, APathWithUriCharactersNamesThatFile) {
  const fs::path path = temp_map("new#1?x=%41.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    store.write(batch(0, 1.0, 10));
  }
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path.parent_path() / "new"));
  EXPECT_EQ(MapStore(path, MapOpen::kView).voxels({0, 0}).size(), 2U);
}

// A file of 0 bytes and an empty SQLite database are no maps (they said "schema version 0; open
// it once for writing").
TEST(MapStore, AnEmptyFileOrDatabaseIsNoMap) {
  const fs::path empty = temp_map("empty.terrain");
  std::ofstream(empty).close();
  expect_store_error(empty, MapOpen::kView, "an empty file (0 bytes), not a map");
  const fs::path database = temp_map("empty-db.terrain");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(database.c_str(), &db), SQLITE_OK);
  sqlite3_exec(db, "PRAGMA page_size = 4096; VACUUM", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  ASSERT_GT(fs::file_size(database), 0U);
  expect_store_error(database, MapOpen::kView, "an empty SQLite database, not a map");
}

// Runs SQL on a map file directly (what a damaged or forged file holds).
void tamper(const fs::path& path, const char* sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "") << ": " << sql;
  sqlite3_close(db);
}

// `verify` checks what the rows mean as well as their bytes: an anchor that is not on Earth (NaN
// reads as "nan"), a pose of 1e300 m, a node index of INT32_MAX, an impossible count; each named,
// where before verify said ok.
TEST(MapStore, VerifyFindsRowsThatMeanNothing) {
  const fs::path path = temp_map("meaning.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    StoreBatch b = batch(0, 1.0, 10);
    b.anchor = Geodetic{49.0, 8.4, 114.0};
    store.write(b);
    store.write(batch(1, 2.0, 20));
    EXPECT_THROW(store.set_anchor(Geodetic{std::nan(""), 8.4, 114.0}), StoreError);
  }
  ASSERT_TRUE(MapStore(path, MapOpen::kView).verify().ok());
  tamper(path,
         "UPDATE meta SET value = 'nan' WHERE key = 'anchor_lat_deg';"
         "UPDATE batches SET px = 1e300 WHERE idx = 1;"
         "INSERT INTO voxel_blocks SELECT 2147483647, node_y, batch + 10, first_ns, count, ground, data FROM voxel_blocks"
         " WHERE node_x = 1 AND batch = 0;"
         "UPDATE voxel_blocks SET ground = count + 1 WHERE node_x = 0 AND batch = 1;");
  const VerifyReport r = MapStore(path, MapOpen::kView).verify();
  const std::vector<std::string> want{"the map's anchor (nan, 8.4", "1 batches with a pose that is no pose",
                                      "1 voxel blocks with a node index out of range",
                                      "1 voxel blocks whose voxel or ground count is impossible"};
  for (const std::string& words : want) {
    bool found = false;
    for (const std::string& p : r.problems) found = found || p.find(words) != std::string::npos;
    EXPECT_TRUE(found) << "no problem says '" << words << "'";
  }
  try {  // anchor() itself refuses it (info and continuing the map ask it)
    static_cast<void>(MapStore(path, MapOpen::kView).anchor());
    ADD_FAILURE() << "a NaN anchor was taken";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("is not on Earth"), std::string::npos) << e.what();
  }
}

// A map missing a table or column of its schema is refused on opening, for writing as well as
// viewing (a dropped textures table was continued by build --map --texture off).
TEST(MapStore, AMapMissingATableOrColumnIsRefused) {
  for (const char* sql : {"DROP TABLE textures", "ALTER TABLE batches DROP COLUMN last_voxel_ns"}) {
    const fs::path path = temp_map("schema.terrain");
    {
      MapStore store(path, MapOpen::kWrite);
      store.begin_session("unit test");
      store.write(batch(0, 1.0, 10));
    }
    tamper(path, sql);
    const std::string words = std::string(sql).starts_with("DROP") ? "lacks its table 'textures'"
                                                                    : "table 'batches' lacks its column 'last_voxel_ns'";
    expect_store_error(path, MapOpen::kView, words);
    expect_store_error(path, MapOpen::kWrite, words);
  }
}

TEST(MapStore, AFullDiskFailsTheBatchAndKeepsEveryCommittedOne) {
  const fs::path path = temp_map("full.terrain");
  std::int64_t committed = -1;
  std::string message;
  {
    MapStore store(path, MapOpen::kWrite);
    store.begin_session("unit test");
    store.write(batch(0, 1.0, 10));
    committed = 0;
    // The file-size limit stands in for a full disk: writes past it fail (SIGXFSZ ignored).
    const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit old_limit{};
    getrlimit(RLIMIT_FSIZE, &old_limit);
    rlimit limit = old_limit;
    limit.rlim_cur = 2U << 20;
    setrlimit(RLIMIT_FSIZE, &limit);
    std::mt19937 rng(5);
    try {
      for (int i = 1; i < 400; ++i) {
        StoreBatch b = batch(i, 1.0 + i, 1000 + i);
        for (int k = 0; k < 4000; ++k) {
          b.voxels.push_back(voxel(k, static_cast<int>(rng() % 5000), 3000 + i, b.stamp_ns, VoxelClass::kNonground));
        }
        store.write(b);
        committed = i;
      }
    } catch (const StoreError& e) {
      message = e.what();
    }
    setrlimit(RLIMIT_FSIZE, &old_limit);
    std::signal(SIGXFSZ, old_handler);
  }
  ASSERT_FALSE(message.empty()) << "the limit was never reached";
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("full"), std::string::npos) << message;
  const MapStore store(path, MapOpen::kView);
  EXPECT_EQ(store.next_batch_index(), committed + 1);
  EXPECT_TRUE(store.verify().ok());
  EXPECT_EQ(store.info().batches, committed + 1);
}

// The grid a map was made with: stored as text, read back as the same number; what is not a
// grid (no number, out of range, voxel and cell disagreeing) is a StoreError naming the map.
TEST(MapStore, TheGridIsStoredAndWhatIsNoGridIsRefused) {
  const fs::path path = temp_map("grid.terrain");
  {
    MapStore store(path, MapOpen::kWrite);
    EXPECT_FALSE(stored_grid(store).has_value());
    store_grid(store, GridConfig{.voxel_size_m = 0.05});
    EXPECT_EQ(store.meta("voxel_size_m"), "0.05");
    EXPECT_EQ(store.meta("cell_size_m"), "0.05");
    ASSERT_TRUE(stored_grid(store).has_value());
    EXPECT_EQ(stored_grid(store)->voxel_size_m, 0.05);
    EXPECT_EQ(stored_mesh_config(store).cell_size_m, 0.05);
  }
  for (const auto& [voxel, cell, words] :
       {std::tuple<const char*, const char*, const char*>{"abc", "0.1", "its voxel_size_m 'abc' is not a size in metres"},
        {"0.1", "-1", "its cell_size_m '-1' is not a size in metres"},
        {"1e300", "1e300", "is not a size in metres"},
        {"0.1 0.2", "0.1", "is not a size in metres"},
        {"0.100000000000000000000000000000000000000000000001", "0.1",
         "its voxel_size_m '0.100000000000000000000000000000…' is not"},
        {"0.1", "0.2", "its voxel and cell sizes disagree (0.1 m, 0.2 m)"}}) {
    {
      MapStore store(path, MapOpen::kWrite);
      store.set_meta("voxel_size_m", voxel);
      store.set_meta("cell_size_m", cell);
    }
    const MapStore store(path, MapOpen::kView);
    try {
      (void)stored_grid(store);
      ADD_FAILURE() << voxel << " / " << cell << " read as a grid";
    } catch (const StoreError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace terrascope
