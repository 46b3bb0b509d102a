// Durability you can choose (MapWriteConfig::durability), tested against a power loss. A test VFS
// wraps SQLite's default one the way an operating system's page cache sits over a disk: every
// write and truncation of a file is held in memory until that file is synced, reads see them, and
// a sync puts them on the disk. A "power loss" drops everything not synced and turns the disk
// off (later writes, syncs and deletions do nothing). Then the map is opened again with the real
// VFS: with `full` every batch reported durable (write() returned) is there; with `normal` the
// same run loses batches — so the test can tell the two apart, and fail.

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/error.hpp"
#include "core/store/map_store.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

// One file's writes and truncations since its last sync, in order.
struct Pending {
  struct Op {
    bool truncate = false;
    sqlite3_int64 offset = 0;  // the write's offset, or the size truncated to
    std::vector<char> data;
  };
  std::vector<Op> ops;
};

struct PageCacheVfs {
  sqlite3_vfs vfs{};
  sqlite3_vfs* real = nullptr;
  bool power_lost = false;
};
PageCacheVfs g_cache;

struct CachedFile {
  sqlite3_file base;  // first: what SQLite holds
  sqlite3_file* real;
  Pending* pending;
};

sqlite3_file* real_of(sqlite3_file* f) { return reinterpret_cast<CachedFile*>(f)->real; }
Pending& pending_of(sqlite3_file* f) { return *reinterpret_cast<CachedFile*>(f)->pending; }

// Puts the file's pending operations on the disk (without syncing it).
int write_back(sqlite3_file* f) {
  sqlite3_file* r = real_of(f);
  for (const Pending::Op& op : pending_of(f).ops) {
    const int rc = op.truncate ? r->pMethods->xTruncate(r, op.offset)
                               : r->pMethods->xWrite(r, op.data.data(), static_cast<int>(op.data.size()), op.offset);
    if (rc != SQLITE_OK) return rc;
  }
  pending_of(f).ops.clear();
  return SQLITE_OK;
}

int cached_close(sqlite3_file* f) {
  // Closed without a power loss, the page cache reaches the disk in its own time.
  if (!g_cache.power_lost) write_back(f);
  sqlite3_file* r = real_of(f);
  const int rc = r->pMethods ? r->pMethods->xClose(r) : SQLITE_OK;
  delete reinterpret_cast<CachedFile*>(f)->pending;
  return rc;
}

int cached_size(sqlite3_file* f, sqlite3_int64* size) {
  sqlite3_file* r = real_of(f);
  const int rc = r->pMethods->xFileSize(r, size);
  if (rc != SQLITE_OK || g_cache.power_lost) return rc;  // after a power loss: the disk only
  for (const Pending::Op& op : pending_of(f).ops) {
    *size = op.truncate ? op.offset : std::max<sqlite3_int64>(*size, op.offset + static_cast<sqlite3_int64>(op.data.size()));
  }
  return SQLITE_OK;
}

int cached_read(sqlite3_file* f, void* out, int amount, sqlite3_int64 offset) {
  sqlite3_file* r = real_of(f);
  char* bytes = static_cast<char*>(out);
  const int rc = r->pMethods->xRead(r, out, amount, offset);
  if ((rc != SQLITE_OK && rc != SQLITE_IOERR_SHORT_READ) || g_cache.power_lost) return rc;
  sqlite3_int64 size = 0;
  r->pMethods->xFileSize(r, &size);
  const sqlite3_int64 end = offset + amount;
  for (const Pending::Op& op : pending_of(f).ops) {
    if (op.truncate) {
      if (op.offset < end) std::memset(bytes + std::max<sqlite3_int64>(0, op.offset - offset), 0,
                                       static_cast<std::size_t>(end - std::max(offset, op.offset)));
      size = op.offset;
      continue;
    }
    const sqlite3_int64 from = std::max(offset, op.offset);
    const sqlite3_int64 to = std::min(end, op.offset + static_cast<sqlite3_int64>(op.data.size()));
    if (from < to) std::memcpy(bytes + (from - offset), op.data.data() + (from - op.offset), static_cast<std::size_t>(to - from));
    size = std::max<sqlite3_int64>(size, op.offset + static_cast<sqlite3_int64>(op.data.size()));
  }
  if (end <= size) return SQLITE_OK;
  const sqlite3_int64 have = std::max<sqlite3_int64>(0, size - offset);
  std::memset(bytes + have, 0, static_cast<std::size_t>(amount - have));
  return SQLITE_IOERR_SHORT_READ;
}

int cached_write(sqlite3_file* f, const void* data, int amount, sqlite3_int64 offset) {
  if (g_cache.power_lost) return SQLITE_OK;  // the disk is off
  const char* bytes = static_cast<const char*>(data);
  pending_of(f).ops.push_back({false, offset, std::vector<char>(bytes, bytes + amount)});
  return SQLITE_OK;
}

int cached_truncate(sqlite3_file* f, sqlite3_int64 size) {
  if (g_cache.power_lost) return SQLITE_OK;
  pending_of(f).ops.push_back({true, size, {}});
  return SQLITE_OK;
}

int cached_sync(sqlite3_file* f, int flags) {
  if (g_cache.power_lost) return SQLITE_OK;
  const int rc = write_back(f);
  if (rc != SQLITE_OK) return rc;
  return real_of(f)->pMethods->xSync(real_of(f), flags);
}

// The rest goes straight to the real file.
int cached_lock(sqlite3_file* f, int l) { return real_of(f)->pMethods->xLock(real_of(f), l); }
int cached_unlock(sqlite3_file* f, int l) { return real_of(f)->pMethods->xUnlock(real_of(f), l); }
int cached_reserved(sqlite3_file* f, int* out) { return real_of(f)->pMethods->xCheckReservedLock(real_of(f), out); }
int cached_control(sqlite3_file* f, int op, void* arg) { return real_of(f)->pMethods->xFileControl(real_of(f), op, arg); }
int cached_sector(sqlite3_file* f) { return real_of(f)->pMethods->xSectorSize(real_of(f)); }
int cached_device(sqlite3_file* f) { return real_of(f)->pMethods->xDeviceCharacteristics(real_of(f)); }
int cached_shm_map(sqlite3_file* f, int page, int size, int extend, void volatile** out) {
  return real_of(f)->pMethods->xShmMap(real_of(f), page, size, extend, out);
}
int cached_shm_lock(sqlite3_file* f, int offset, int n, int flags) {
  return real_of(f)->pMethods->xShmLock(real_of(f), offset, n, flags);
}
void cached_shm_barrier(sqlite3_file* f) { real_of(f)->pMethods->xShmBarrier(real_of(f)); }
int cached_shm_unmap(sqlite3_file* f, int remove) { return real_of(f)->pMethods->xShmUnmap(real_of(f), remove); }

const sqlite3_io_methods kCachedMethods = {
    2,  // with the WAL index (shared memory); no memory-mapped reads
    cached_close,  cached_read,     cached_write,  cached_truncate,    cached_sync,      cached_size,
    cached_lock,   cached_unlock,   cached_reserved, cached_control,   cached_sector,    cached_device,
    cached_shm_map, cached_shm_lock, cached_shm_barrier, cached_shm_unmap, nullptr,       nullptr};

int cached_open(sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out_flags) {
  auto* file = reinterpret_cast<CachedFile*>(f);
  file->real = reinterpret_cast<sqlite3_file*>(file + 1);
  file->pending = new Pending;
  file->base.pMethods = nullptr;
  const int rc = g_cache.real->xOpen(g_cache.real, name, file->real, flags, out_flags);
  if (rc != SQLITE_OK) {
    delete file->pending;
    return rc;
  }
  file->base.pMethods = &kCachedMethods;
  return SQLITE_OK;
}

int cached_delete(sqlite3_vfs*, const char* name, int sync_dir) {
  return g_cache.power_lost ? SQLITE_OK : g_cache.real->xDelete(g_cache.real, name, sync_dir);
}
int cached_access(sqlite3_vfs*, const char* name, int flags, int* out) {
  return g_cache.real->xAccess(g_cache.real, name, flags, out);
}
int cached_full_path(sqlite3_vfs*, const char* name, int n, char* out) {
  return g_cache.real->xFullPathname(g_cache.real, name, n, out);
}
int cached_random(sqlite3_vfs*, int n, char* out) { return g_cache.real->xRandomness(g_cache.real, n, out); }
int cached_sleep(sqlite3_vfs*, int us) { return g_cache.real->xSleep(g_cache.real, us); }
int cached_time(sqlite3_vfs*, double* out) { return g_cache.real->xCurrentTime(g_cache.real, out); }
int cached_error(sqlite3_vfs*, int n, char* out) { return g_cache.real->xGetLastError(g_cache.real, n, out); }

// Makes the page-cache VFS SQLite's default while it lives.
struct PageCacheScope {
  PageCacheScope() {
    g_cache.real = sqlite3_vfs_find(nullptr);
    g_cache.power_lost = false;
    sqlite3_vfs& v = g_cache.vfs;
    v = sqlite3_vfs{};
    v.iVersion = 1;
    v.szOsFile = static_cast<int>(sizeof(CachedFile)) + g_cache.real->szOsFile;
    v.mxPathname = g_cache.real->mxPathname;
    v.zName = "terrascope-page-cache";
    v.xOpen = cached_open;
    v.xDelete = cached_delete;
    v.xAccess = cached_access;
    v.xFullPathname = cached_full_path;
    v.xRandomness = cached_random;
    v.xSleep = cached_sleep;
    v.xCurrentTime = cached_time;
    v.xGetLastError = cached_error;
    sqlite3_vfs_register(&v, 1);
  }
  ~PageCacheScope() {
    sqlite3_vfs_unregister(&g_cache.vfs);
    sqlite3_vfs_register(g_cache.real, 1);
  }
};

StoreBatch a_batch(std::int64_t index) {
  StoreBatch b;
  b.index = index;
  b.stamp_ns = (1 + index) * 100'000'000;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.4 * static_cast<double>(index), 0.0, 1.5);
  b.T_world_lidar = T;
  for (int i = 0; i < 50; ++i) {
    ColoredVoxel v;
    v.key = {i, static_cast<std::int32_t>(index), 3};
    v.stamp_ns = b.stamp_ns + i;
    v.cls = VoxelClass::kGround;
    b.voxels.push_back(v);
  }
  return b;
}

// Writes batches until the power goes, after the batch `lost_after` (chosen by the caller);
// returns how many batches the map holds when opened again with the real disk (0 when what is
// left is no map at all).
std::int64_t batches_after_power_loss(const fs::path& path, Durability durability, std::int64_t lost_after) {
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(path.string() + suffix);
  {
    const PageCacheScope cache;
    MapStore store(path, MapOpen::kWrite, MapWriteConfig{.durability = durability});
    store.begin_session("power loss test");
    for (std::int64_t i = 0; i <= lost_after; ++i) store.write(a_batch(i));  // each returned: reported durable
    g_cache.power_lost = true;
  }  // the store closes with the disk off
  fs::remove(path.string() + "-shm");  // the WAL index lived in memory: rebuilt from the log
  std::int64_t found = 0;
  try {
    found = static_cast<std::int64_t>(MapStore(path, MapOpen::kRead).trajectory().size());
  } catch (const StoreError& e) {
    std::printf("  (the map did not open: %s)\n", e.what());
  }
  std::printf("%s: power lost after batch %lld reported durable: %lld of %lld batches in the map\n",
              durability == Durability::kFull ? "full" : "normal", static_cast<long long>(lost_after),
              static_cast<long long>(found), static_cast<long long>(lost_after + 1));
  return found;
}

TEST(PowerLoss, WithFullDurabilityNoBatchReportedDurableIsLost) {
  const fs::path dir = fs::temp_directory_path() / ("terrascope_power_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 3; ++trial) {
    const auto lost_after = static_cast<std::int64_t>(3 + rng() % 20);
    EXPECT_EQ(batches_after_power_loss(dir / "full.terrain", Durability::kFull, lost_after), lost_after + 1)
        << "power lost after batch " << lost_after;
  }
  fs::remove_all(dir);
}

TEST(PowerLoss, WithNormalDurabilityTheSameRunLosesBatches) {
  const fs::path dir = fs::temp_directory_path() / ("terrascope_power_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 3; ++trial) {
    const auto lost_after = static_cast<std::int64_t>(3 + rng() % 20);
    EXPECT_LT(batches_after_power_loss(dir / "normal.terrain", Durability::kNormal, lost_after), lost_after + 1)
        << "power lost after batch " << lost_after;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace terrascope
