// MapStore: opening a map (schema check, migration), its settings and sessions. Writing is in
// map_store_write.cpp, reading in map_store_read.cpp, info() and verify() in map_store_verify.cpp.
#include "core/store/map_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>

#include "core/store/map_store_impl.hpp"

namespace terrascope {
namespace {

using map_store_detail::Statement;

constexpr const char* kFormat = "terrascope-map";

// The schema, one step per version: a map of version v is migrated by running steps v … latest.
const std::array<const char*, kMapSchemaVersion> kMigrations = {
    // 0 → 1
    "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
    "CREATE TABLE sessions(id INTEGER PRIMARY KEY, started_unix INTEGER NOT NULL, source TEXT NOT NULL);"
    "CREATE TABLE batches(idx INTEGER PRIMARY KEY, session INTEGER NOT NULL, stamp_ns INTEGER NOT NULL,"
    " voxels INTEGER NOT NULL, px REAL, py REAL, pz REAL, qw REAL, qx REAL, qy REAL, qz REAL);"
    "CREATE INDEX batches_by_time ON batches(stamp_ns);"
    "CREATE TABLE voxel_blocks(node_x INTEGER NOT NULL, node_y INTEGER NOT NULL, batch INTEGER NOT NULL,"
    " first_ns INTEGER NOT NULL, count INTEGER NOT NULL, ground INTEGER NOT NULL, data BLOB NOT NULL,"
    " PRIMARY KEY(node_x, node_y, batch));"
    "CREATE TABLE node_colors(node_x INTEGER NOT NULL, node_y INTEGER NOT NULL, created_ns INTEGER NOT NULL,"
    " batch INTEGER NOT NULL, data BLOB NOT NULL, PRIMARY KEY(node_x, node_y));"
    "CREATE TABLE textures(node_x INTEGER NOT NULL, node_y INTEGER NOT NULL, valid_from_ns INTEGER NOT NULL,"
    " stamp_ns INTEGER NOT NULL, revision INTEGER NOT NULL, codec INTEGER NOT NULL, data BLOB NOT NULL,"
    " PRIMARY KEY(node_x, node_y, valid_from_ns));"
    "CREATE INDEX textures_by_time ON textures(node_x, node_y, stamp_ns);",
    // 1 → 2: the newest first-seen time of each batch's voxels. Merging a node's blocks loses
    // their batch numbers; this time still cuts the merged block exactly at a batch.
    "ALTER TABLE batches ADD COLUMN last_voxel_ns INTEGER;"
};

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

void MapStore::Impl::open(const std::filesystem::path& path) {
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (mode != MapOpen::kWrite && !exists) throw StoreError(where + ": no such map file");
  if (exists && std::filesystem::is_directory(path, ec)) throw StoreError(where + ": is a folder, not a map file");

  int flags = SQLITE_OPEN_URI | SQLITE_OPEN_NOMUTEX;
  std::string uri = "file:" + path.string();
  if (mode == MapOpen::kWrite) {
    flags |= SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
    if (exists && ::access(path.c_str(), W_OK) != 0) {
      throw StoreError(where + ": the map file is read-only; open it for viewing, or copy it to continue it");
    }
  } else {
    flags |= SQLITE_OPEN_READONLY;
    // A read-only file (or folder) cannot take the WAL's shared-memory file: read it as an
    // immutable file. A writer closed cleanly leaves no WAL behind.
    const bool writable = ::access(path.c_str(), W_OK) == 0 && ::access(path.parent_path().empty() ? "." : path.parent_path().c_str(), W_OK) == 0;
    uri += mode == MapOpen::kView && !writable ? "?immutable=1" : "?mode=ro";
  }
  const int rc = sqlite3_open_v2(uri.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    throw StoreError(where + ": cannot open the map: " + message);
  }
  sqlite3_extended_result_codes(db, 0);
  sqlite3_busy_timeout(db, 5000);
}

// Is it a map, and of which schema?
std::int64_t MapStore::Impl::schema_version() const {
  const std::int64_t version = scalar("PRAGMA user_version");
  const std::int64_t tables = scalar("SELECT count(*) FROM sqlite_schema");
  if (version > kMapSchemaVersion) {
    throw StoreError(where + ": the map has schema version " + std::to_string(version) +
                     ", newer than this Terrascope reads (" + std::to_string(kMapSchemaVersion) +
                     "): open it with a newer Terrascope");
  }
  if (version == 0 && tables > 0) throw StoreError(where + ": an SQLite database, but not a Terrascope map");
  if (version > 0) {
    const auto format = [&]() -> std::optional<std::string> {
      Statement s = prepare("SELECT value FROM meta WHERE key = 'format'");
      return s.step() ? std::optional(s.text(0)) : std::nullopt;
    }();
    if (format != kFormat) throw StoreError(where + ": an SQLite database, but not a Terrascope map");
  }
  return version;
}

void MapStore::Impl::migrate(std::int64_t version) {
  exec("BEGIN IMMEDIATE", "starting the migration");
  try {
    for (std::int64_t v = version; v < kMapSchemaVersion; ++v) {
      exec(kMigrations[static_cast<std::size_t>(v)], "migrating the schema");
    }
    if (version == 0) {
      Statement s = prepare("INSERT INTO meta(key, value) VALUES ('format', ?)");
      s.bind(1, std::string(kFormat)).run();
    }
    exec(("PRAGMA user_version=" + std::to_string(kMapSchemaVersion)).c_str(), "setting the version");
    exec("COMMIT", "committing the migration");
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

MapStore::MapStore(const std::filesystem::path& path, MapOpen mode, MapWriteConfig write)
    : path_(path), impl_(std::make_unique<Impl>()), write_config_(write) {
  impl_->where = path.string();
  impl_->mode = mode;
  impl_->open(path);
  const std::int64_t version = impl_->schema_version();
  if (mode != MapOpen::kWrite) {
    if (version < kMapSchemaVersion) {
      throw StoreError(impl_->where + ": the map has schema version " + std::to_string(version) +
                       "; open it once for writing to migrate it to version " + std::to_string(kMapSchemaVersion));
    }
    return;
  }
  impl_->exec("PRAGMA journal_mode=WAL", "switching to WAL");
  impl_->exec("PRAGMA synchronous=NORMAL", "setting synchronous");  // a process crash loses nothing committed
  if (version < kMapSchemaVersion) impl_->migrate(version);
}

MapStore::~MapStore() = default;

std::optional<std::string> MapStore::meta(const std::string& key) const {
  Statement s = impl_->prepare("SELECT value FROM meta WHERE key = ?");
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

void MapStore::set_meta(const std::string& key, const std::string& value) {
  Statement s = impl_->prepare("INSERT INTO meta(key, value) VALUES (?, ?) ON CONFLICT(key) DO UPDATE SET value = excluded.value");
  s.bind(1, key).bind(2, value).run();
}

std::optional<Geodetic> MapStore::anchor() const {
  const auto lat = meta("anchor_lat_deg"), lon = meta("anchor_lon_deg"), alt = meta("anchor_alt_m");
  if (!lat || !lon || !alt) return std::nullopt;
  try {
    return Geodetic{std::stod(*lat), std::stod(*lon), std::stod(*alt)};
  } catch (const std::exception&) {
    throw StoreError(impl_->where + ": the map's anchor does not parse");
  }
}

void MapStore::set_anchor(const Geodetic& anchor) {
  auto text = [](double v) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.17g", v);
    return std::string(buffer);
  };
  set_meta("anchor_lat_deg", text(anchor.lat_deg));
  set_meta("anchor_lon_deg", text(anchor.lon_deg));
  set_meta("anchor_alt_m", text(anchor.alt_m));
}

std::int64_t MapStore::begin_session(const std::string& source) {
  Statement s = impl_->prepare("INSERT INTO sessions(started_unix, source) VALUES (?, ?)");
  s.bind(1, unix_now()).bind(2, source).run();
  impl_->session = sqlite3_last_insert_rowid(impl_->db);
  return impl_->session;
}

void remove_map_files(const std::filesystem::path& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::filesystem::remove(path.string() + suffix, ec);
}

}  // namespace terrascope
