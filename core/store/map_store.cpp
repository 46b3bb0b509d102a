// MapStore: opening a map (schema check, migration), its settings and sessions. Writing is in
// map_store_write.cpp, reading in map_store_read.cpp, info() and verify() in map_store_verify.cpp.
#include "core/store/map_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/base/timestamp.hpp"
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

// `path` as the path of an SQLite "file:" URI: every byte but letters, digits and "-._~/"
// percent-encoded, so that a "#", "?" or "%" in a file name stays part of the name.
std::string uri_path(const std::filesystem::path& path) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : path.string()) {
    const auto u = static_cast<unsigned char>(c);
    if ((u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z') || (u >= '0' && u <= '9') || c == '-' || c == '.' ||
        c == '_' || c == '~' || c == '/') {
      out += c;
    } else {
      out += '%';
      out += kHex[u >> 4];
      out += kHex[u & 15U];
    }
  }
  return out;
}

std::uintmax_t file_size_or_zero(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  return ec ? 0 : size;
}

std::int64_t unix_now() {
  return wall_clock_ns() / 1'000'000'000;
}

}  // namespace

void MapStore::Impl::open(const std::filesystem::path& path) {
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (mode != MapOpen::kWrite && !exists) throw StoreError(where + ": no such map file");
  if (exists && std::filesystem::is_directory(path, ec)) throw StoreError(where + ": is a folder, not a map file");

  // The write-ahead log a writer that did not close left (a crash, or one still writing): its
  // batches are committed and must be read, never skipped.
  const std::uintmax_t wal_bytes = file_size_or_zero(path.string() + "-wal");
  if (mode != MapOpen::kWrite && file_size_or_zero(path) == 0 && wal_bytes == 0) {
    throw StoreError(where + ": an empty file (0 bytes), not a map");
  }

  int flags = SQLITE_OPEN_URI | SQLITE_OPEN_NOMUTEX;
  std::string uri = "file:" + uri_path(path);
  if (mode == MapOpen::kWrite) {
    flags |= SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
    if (exists && ::access(path.c_str(), W_OK) != 0) {
      throw StoreError(where + ": the map file is read-only; open it for viewing, or copy it to continue it");
    }
  } else {
    flags |= SQLITE_OPEN_READONLY;
    // A file (or folder) this user may not write cannot take the WAL index (-shm). Without a
    // write-ahead log (a writer that closed cleanly leaves none) it is read as an immutable
    // file; with one, SQLite reads the log through the -shm the writer left, read-only, and a
    // map it cannot read that way is refused below rather than shown without its newest batches.
    const bool writable = ::access(path.c_str(), W_OK) == 0 &&
                          ::access(path.parent_path().empty() ? "." : path.parent_path().c_str(), W_OK) == 0;
    uri += mode == MapOpen::kView && !writable && wal_bytes == 0 ? "?immutable=1" : "?mode=ro";
  }
  const int rc = sqlite3_open_v2(uri.c_str(), &db, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    throw StoreError(where + ": cannot open the map: " + message);
  }
  sqlite3_extended_result_codes(db, 0);
  sqlite3_busy_timeout(db, 5000);
  if (mode != MapOpen::kWrite && wal_bytes > 0 &&
      sqlite3_exec(db, "SELECT count(*) FROM sqlite_schema", nullptr, nullptr, nullptr) != SQLITE_OK) {
    throw StoreError(where + ": has a write-ahead log of " + std::to_string(wal_bytes) +
                     " bytes from a writer that did not close (" + sqlite3_errmsg(db) +
                     "), which this user cannot read without writing beside the map: open it once as a user "
                     "who may write its folder, or copy the map with its -wal and -shm files");
  }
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
  if (version == 0 && mode != MapOpen::kWrite) throw StoreError(where + ": an empty SQLite database, not a map");
  if (version > 0) {
    const auto format = [&]() -> std::optional<std::string> {
      Statement s = prepare("SELECT value FROM meta WHERE key = 'format'");
      return s.step() ? std::optional(s.text(0)) : std::nullopt;
    }();
    if (format != kFormat) throw StoreError(where + ": an SQLite database, but not a Terrascope map");
  }
  return version;
}

namespace {

// The tables and columns of the current schema, derived once by running every migration on an
// empty in-memory database (so kMigrations stays their one source): table → column names.
const std::vector<std::pair<std::string, std::vector<std::string>>>& current_schema() {
  static const auto schema = [] {
    std::vector<std::pair<std::string, std::vector<std::string>>> out;
    sqlite3* mem = nullptr;
    sqlite3_open(":memory:", &mem);
    for (const char* step : kMigrations) sqlite3_exec(mem, step, nullptr, nullptr, nullptr);
    sqlite3_stmt* tables = nullptr;
    sqlite3_prepare_v2(mem, "SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name", -1, &tables, nullptr);
    while (sqlite3_step(tables) == SQLITE_ROW) {
      out.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(tables, 0)), std::vector<std::string>{});
    }
    sqlite3_finalize(tables);
    for (auto& [table, columns] : out) {
      sqlite3_stmt* s = nullptr;
      sqlite3_prepare_v2(mem, "SELECT name FROM pragma_table_info(?)", -1, &s, nullptr);
      sqlite3_bind_text(s, 1, table.c_str(), -1, SQLITE_TRANSIENT);
      while (sqlite3_step(s) == SQLITE_ROW) columns.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)));
      sqlite3_finalize(s);
    }
    sqlite3_close(mem);
    return out;
  }();
  return schema;
}

}  // namespace

void MapStore::Impl::check_schema() const {
  for (const auto& [table, columns] : current_schema()) {
    Statement s = prepare("SELECT name FROM pragma_table_info(?)");
    s.bind(1, table);
    std::vector<std::string> have;
    while (s.step()) have.push_back(s.text(0));
    if (have.empty()) throw StoreError(where + ": the map lacks its table '" + table + "' (damaged, or not written by Terrascope)");
    for (const std::string& column : columns) {
      if (std::find(have.begin(), have.end(), column) == have.end()) {
        throw StoreError(where + ": the map's table '" + table + "' lacks its column '" + column + "'");
      }
    }
  }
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
    impl_->check_schema();
    return;
  }
  impl_->exec("PRAGMA journal_mode=WAL", "switching to WAL");
  impl_->exec(write.durability == Durability::kFull ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL",
              "setting synchronous");  // MapWriteConfig::durability says what each promises
  if (version < kMapSchemaVersion) impl_->migrate(version);
  impl_->check_schema();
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
  Geodetic g;
  try {
    g = Geodetic{std::stod(*lat), std::stod(*lon), std::stod(*alt)};
  } catch (const std::exception&) {
    throw StoreError(impl_->where + ": the map's anchor does not parse");
  }
  if (!on_earth(g)) {
    throw StoreError(impl_->where + ": the map's anchor (" + *lat + ", " + *lon + ", " + *alt + ") is not on Earth");
  }
  return g;
}

void MapStore::set_anchor(const Geodetic& anchor) {
  if (!on_earth(anchor)) throw StoreError(impl_->where + ": an anchor that is not on Earth is not stored");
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
