#include "core/store/map_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <deque>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <unordered_map>
#include <unordered_set>

namespace terrascope {
namespace {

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

class Statement {
 public:
  Statement(sqlite3* db, const char* sql, const std::string& where) : db_(db), where_(where) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail("prepare");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(stmt_, i, v), "bind");
    return *this;
  }
  Statement& bind(int i, double v) {
    check(sqlite3_bind_double(stmt_, i, v), "bind");
    return *this;
  }
  Statement& bind(int i, const std::string& v) {
    check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT), "bind");
    return *this;
  }
  Statement& bind(int i, std::span<const std::uint8_t> v) {
    check(sqlite3_bind_blob64(stmt_, i, v.data(), v.size(), SQLITE_STATIC), "bind");
    return *this;
  }
  Statement& bind_null(int i) {
    check(sqlite3_bind_null(stmt_, i), "bind");
    return *this;
  }
  // True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail("step");
  }
  void run() {
    while (step()) {
    }
    reset();
  }
  void reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  std::int64_t i64(int c) const { return sqlite3_column_int64(stmt_, c); }
  int type(int c) const { return sqlite3_column_type(stmt_, c); }
  double f64(int c) const { return sqlite3_column_double(stmt_, c); }
  bool null(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)))
             : std::string();
  }
  std::span<const std::uint8_t> blob(int c) const {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, c));
    return {p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c))};
  }

 private:
  void check(int rc, const char* what) {
    if (rc != SQLITE_OK) fail(what);
  }
  [[noreturn]] void fail(const char* what) {
    const int rc = sqlite3_errcode(db_);
    std::string message = where_ + ": " + what + " failed: " + sqlite3_errmsg(db_);
    if (rc == SQLITE_NOTADB) message = where_ + ": not a Terrascope map (not an SQLite database)";
    if (rc == SQLITE_CORRUPT) message = where_ + ": the map file is damaged (" + sqlite3_errmsg(db_) + ")";
    if (rc == SQLITE_FULL) message += " (the disk or the file size limit is full)";
    if (rc == SQLITE_IOERR) message += " (the disk may be full, or failing)";
    sqlite3_reset(stmt_);
    throw StoreError(message);
  }

  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string where_;
};

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

struct MapStore::Impl {
  sqlite3* db = nullptr;
  std::string where;
  MapOpen mode = MapOpen::kRead;
  std::int64_t session = 0;
  // Merges not done yet: (node, merge its blocks up to this batch), oldest first, a node once.
  std::deque<std::pair<NodeKey, std::int64_t>> compactions;

  ~Impl() {
    statements.clear();
    if (db == nullptr) return;
    if (mode == MapOpen::kWrite) {
      // Checkpoint the WAL into the file and leave it in rollback-journal mode: a closed map is
      // one file that opens read-only anywhere.
      sqlite3_exec(db, "PRAGMA journal_mode=DELETE", nullptr, nullptr, nullptr);
    }
    sqlite3_close_v2(db);
  }

  void exec(const char* sql, const char* what) const {
    char* error = nullptr;
    const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &error);
    if (rc != SQLITE_OK) {
      std::string message = where + ": " + what + " failed: " + (error ? error : sqlite3_errstr(rc));
      sqlite3_free(error);
      if (rc == SQLITE_FULL) message += " (the disk or the file size limit is full)";
      if (rc == SQLITE_IOERR) message += " (the disk may be full, or failing)";
      if (rc == SQLITE_NOTADB) message = where + ": not a Terrascope map (not an SQLite database)";
      if (rc == SQLITE_CORRUPT) message = where + ": the map file is damaged (" + what + ")";
      throw StoreError(message);
    }
  }
  Statement prepare(const char* sql) const { return Statement(db, sql, where); }
  // A statement prepared once per connection (the writer's, run for every batch).
  Statement& cached(const char* sql) {
    std::unique_ptr<Statement>& s = statements[sql];
    if (!s) s = std::make_unique<Statement>(db, sql, where);
    return *s;
  }
  std::unordered_map<const char*, std::unique_ptr<Statement>> statements;
  Blob blank_texture;  // encoded once per codec
  TextureCodec blank_codec = TextureCodec::kZstd;

  std::int64_t scalar(const char* sql, std::int64_t otherwise = 0) const {
    Statement s = prepare(sql);
    if (!s.step() || s.null(0)) return otherwise;
    return s.i64(0);
  }
};

MapStore::MapStore(const std::filesystem::path& path, MapOpen mode, MapWriteConfig write)
    : path_(path), impl_(std::make_unique<Impl>()), write_config_(write) {
  impl_->where = path.string();
  impl_->mode = mode;
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (mode != MapOpen::kWrite && !exists) throw StoreError(impl_->where + ": no such map file");
  if (exists && std::filesystem::is_directory(path, ec)) throw StoreError(impl_->where + ": is a folder, not a map file");

  int flags = SQLITE_OPEN_URI | SQLITE_OPEN_NOMUTEX;
  std::string uri = "file:" + path.string();
  if (mode == MapOpen::kWrite) {
    flags |= SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
    if (exists && ::access(path.c_str(), W_OK) != 0) {
      throw StoreError(impl_->where + ": the map file is read-only; open it for viewing, or copy it to continue it");
    }
  } else {
    flags |= SQLITE_OPEN_READONLY;
    // A read-only file (or folder) cannot take the WAL's shared-memory file: read it as an
    // immutable file. A writer closed cleanly leaves no WAL behind.
    const bool writable = ::access(path.c_str(), W_OK) == 0 && ::access(path.parent_path().empty() ? "." : path.parent_path().c_str(), W_OK) == 0;
    uri += mode == MapOpen::kView && !writable ? "?immutable=1" : "?mode=ro";
  }
  const int rc = sqlite3_open_v2(uri.c_str(), &impl_->db, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = impl_->db ? sqlite3_errmsg(impl_->db) : sqlite3_errstr(rc);
    throw StoreError(impl_->where + ": cannot open the map: " + message);
  }
  sqlite3_extended_result_codes(impl_->db, 0);
  sqlite3_busy_timeout(impl_->db, 5000);

  // Is it a map, and of which schema?
  const std::int64_t version = impl_->scalar("PRAGMA user_version");
  const std::int64_t tables = impl_->scalar("SELECT count(*) FROM sqlite_schema");
  if (version > kMapSchemaVersion) {
    throw StoreError(impl_->where + ": the map has schema version " + std::to_string(version) +
                     ", newer than this Terrascope reads (" + std::to_string(kMapSchemaVersion) +
                     "): open it with a newer Terrascope");
  }
  if (version == 0 && tables > 0) throw StoreError(impl_->where + ": an SQLite database, but not a Terrascope map");
  if (version > 0) {
    const auto format = [&]() -> std::optional<std::string> {
      Statement s = impl_->prepare("SELECT value FROM meta WHERE key = 'format'");
      return s.step() ? std::optional(s.text(0)) : std::nullopt;
    }();
    if (format != kFormat) throw StoreError(impl_->where + ": an SQLite database, but not a Terrascope map");
  }
  if (mode != MapOpen::kWrite) {
    if (version < kMapSchemaVersion) {
      throw StoreError(impl_->where + ": the map has schema version " + std::to_string(version) +
                       "; open it once for writing to migrate it to version " + std::to_string(kMapSchemaVersion));
    }
    return;
  }
  impl_->exec("PRAGMA journal_mode=WAL", "switching to WAL");
  impl_->exec("PRAGMA synchronous=NORMAL", "setting synchronous");  // a process crash loses nothing committed
  if (version < kMapSchemaVersion) {
    impl_->exec("BEGIN IMMEDIATE", "starting the migration");
    try {
      for (std::int64_t v = version; v < kMapSchemaVersion; ++v) {
        impl_->exec(kMigrations[static_cast<std::size_t>(v)], "migrating the schema");
      }
      if (version == 0) {
        Statement s = impl_->prepare("INSERT INTO meta(key, value) VALUES ('format', ?)");
        s.bind(1, std::string(kFormat)).run();
      }
      impl_->exec(("PRAGMA user_version=" + std::to_string(kMapSchemaVersion)).c_str(), "setting the version");
      impl_->exec("COMMIT", "committing the migration");
    } catch (...) {
      sqlite3_exec(impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }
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

StoreWriteTimes MapStore::write(const StoreBatch& batch) {
  if (impl_->mode != MapOpen::kWrite) throw StoreError(impl_->where + ": opened for reading only");
  StoreWriteTimes times;
  auto lap = [last = std::chrono::steady_clock::now()](double& into) mutable {
    const auto now = std::chrono::steady_clock::now();
    into += std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
  };
  impl_->exec("BEGIN IMMEDIATE", "starting a batch");
  try {
    if (batch.anchor) set_anchor(*batch.anchor);
    if (batch.is_batch) {
      Statement& s = impl_->cached(
          "INSERT INTO batches(idx, session, stamp_ns, voxels, px, py, pz, qw, qx, qy, qz, last_voxel_ns)"
          " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
      s.bind(1, batch.index).bind(2, impl_->session).bind(3, batch.stamp_ns);
      s.bind(4, static_cast<std::int64_t>(batch.voxels.size()));
      if (batch.voxels.empty()) {
        s.bind_null(12);
      } else {
        std::int64_t last = batch.voxels.front().stamp_ns;
        for (const ColoredVoxel& v : batch.voxels) last = std::max(last, v.stamp_ns);
        s.bind(12, last);
      }
      if (batch.T_world_lidar) {
        const Eigen::Vector3d t = batch.T_world_lidar->translation();
        const Eigen::Quaterniond q(batch.T_world_lidar->linear());
        s.bind(5, t.x()).bind(6, t.y()).bind(7, t.z()).bind(8, q.w()).bind(9, q.x()).bind(10, q.y()).bind(11, q.z());
      } else {
        for (int i = 5; i <= 11; ++i) s.bind_null(i);
      }
      s.run();
    }
    if (!batch.voxels.empty()) {
      // One block per node: the batch's voxels grouped by node, in registration order.
      std::map<NodeKey, std::vector<ColoredVoxel>> by_node;
      for (const ColoredVoxel& v : batch.voxels) by_node[node_of(v.key)].push_back(v);
      Statement& s = impl_->cached(
          "INSERT INTO voxel_blocks(node_x, node_y, batch, first_ns, count, ground, data) VALUES (?, ?, ?, ?, ?, ?, ?)");
      for (const auto& [key, voxels] : by_node) {
        std::int64_t first = std::numeric_limits<std::int64_t>::max();
        std::int64_t ground = 0;
        for (const ColoredVoxel& v : voxels) {
          first = std::min(first, v.stamp_ns);
          ground += v.cls == VoxelClass::kGround ? 1 : 0;
        }
        const Blob data = encode_voxels(voxels);
        s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, batch.index).bind(4, first);
        s.bind(5, static_cast<std::int64_t>(voxels.size())).bind(6, ground).bind(7, data);
        s.run();
      }
    }
    lap(times.voxels_ms);
    auto& queue = impl_->compactions;
    for (const NodeKey& key : batch.compact) {
      const auto queued = std::find_if(queue.begin(), queue.end(), [&](const auto& c) { return c.first == key; });
      if (queued != queue.end()) {
        queued->second = batch.index;
      } else {
        queue.emplace_back(key, batch.index);
      }
    }
    // If this write fails, the merges it took are lost with it: the blocks stay as they were.
    const auto t_compact = std::chrono::steady_clock::now();
    while (!queue.empty()) {
      const auto [key, through] = queue.front();
      queue.pop_front();
      const std::size_t merged = compact_node(key, through);
      times.compacted_nodes += merged > 0 ? 1 : 0;
      times.compacted_voxels += merged;
      const double spent = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_compact).count();
      if (batch.is_batch && spent >= write_config_.compaction_budget_ms) break;
    }
    lap(times.compact_ms);
    if (!batch.node_colors.empty()) {
      Statement& s = impl_->cached(
          "INSERT INTO node_colors(node_x, node_y, created_ns, batch, data) VALUES (?, ?, ?, ?, ?)"
          " ON CONFLICT(node_x, node_y) DO UPDATE SET batch = excluded.batch, data = excluded.data");
      for (const StoreBatch::NodeColors& c : batch.node_colors) {
        s.bind(1, std::int64_t{c.key.x}).bind(2, std::int64_t{c.key.y}).bind(3, c.created_ns).bind(4, batch.index);
        s.bind(5, c.colors).run();
      }
    }
    lap(times.colors_ms);
    if (!batch.textures.empty() || !batch.new_nodes.empty()) {
      Statement& latest = impl_->cached(
          "SELECT valid_from_ns FROM textures WHERE node_x = ? AND node_y = ? ORDER BY valid_from_ns DESC LIMIT 1");
      Statement& update = impl_->cached(
          "UPDATE textures SET stamp_ns = ?, revision = ?, codec = ?, data = ? WHERE node_x = ? AND node_y = ? AND "
          "valid_from_ns = ?");
      Statement& insert = impl_->cached(
          "INSERT OR REPLACE INTO textures(node_x, node_y, valid_from_ns, stamp_ns, revision, codec, data)"
          " VALUES (?, ?, ?, ?, ?, ?, ?)");
      auto put = [&](NodeKey key, std::int64_t stamp, std::uint64_t revision, const Blob& data) {
        latest.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y});
        const std::optional<std::int64_t> from = latest.step() ? std::optional(latest.i64(0)) : std::nullopt;
        latest.reset();
        const auto codec = static_cast<std::int64_t>(write_config_.texture_codec);
        if (from && stamp >= *from && stamp - *from < write_config_.texture_version_period_ns) {
          update.bind(1, stamp).bind(2, static_cast<std::int64_t>(revision)).bind(3, codec).bind(4, data);
          update.bind(5, std::int64_t{key.x}).bind(6, std::int64_t{key.y}).bind(7, *from).run();
        } else {
          insert.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, stamp).bind(4, stamp);
          insert.bind(5, static_cast<std::int64_t>(revision)).bind(6, codec).bind(7, data).run();
        }
      };
      std::unordered_set<NodeKey, NodeKeyHash> written;
      for (const StoreBatch::Texture& t : batch.textures) {
        put(t.key, t.stamp_ns, t.revision, encode_texture(*t.texels, write_config_.texture_codec));
        written.insert(t.key);
      }
      if (!batch.new_nodes.empty() && meta("textures") == "on") {
        // The blank texture of a node no camera has seen yet: the same bytes every time.
        if (impl_->blank_texture.empty() || impl_->blank_codec != write_config_.texture_codec) {
          impl_->blank_texture = encode_texture(std::vector<std::uint32_t>(kTextureTexels, 0U), write_config_.texture_codec);
          impl_->blank_codec = write_config_.texture_codec;
        }
        for (const NodeKey& key : batch.new_nodes) {
          if (!written.contains(key)) put(key, batch.stamp_ns, 0, impl_->blank_texture);
        }
      }
    }
    lap(times.textures_ms);
    impl_->exec("COMMIT", "committing a batch");
    lap(times.commit_ms);
  } catch (const StoreError& e) {
    sqlite3_exec(impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw StoreError(std::string(e.what()) + "; batch " + std::to_string(batch.index) +
                     " was not written, the map keeps every batch before it");
  } catch (...) {
    sqlite3_exec(impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  return times;
}

std::size_t MapStore::compactions_queued() const { return impl_->compactions.size(); }

// Size-tiered: the newest blocks up to `through` are merged, and older ones with them while
// each is no larger than what is merged so far. A node read back and left again merges its
// new voxels (and the blocks of about their size), not all its voxels each time: its blocks
// grow in sizes like a binary counter's digits, a few per node, and a voxel is rewritten
// about log₂(visits) times. Blocks after `through` (the node came back while the merge waited)
// are left alone, so the merged block's batch is never newer than one a reader has seen
// committed before it read the node back.
std::size_t MapStore::compact_node(NodeKey key, std::int64_t through) {
  Statement& sizes = impl_->cached(
      "SELECT batch, count FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND batch <= ? ORDER BY batch DESC");
  sizes.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, through);
  std::int64_t first_batch = 0, merged_count = 0, blocks = 0;
  while (sizes.step()) {
    const std::int64_t count = sizes.i64(1);
    if (blocks > 0 && count > merged_count) break;
    first_batch = sizes.i64(0);
    merged_count += count;
    ++blocks;
  }
  sizes.reset();
  if (blocks < 2) return 0;
  Statement& read = impl_->cached(
      "SELECT batch, first_ns, ground, data FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND batch BETWEEN ? AND ?"
      " ORDER BY batch");
  read.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, first_batch).bind(4, through);
  std::vector<ColoredVoxel> voxels;
  voxels.reserve(static_cast<std::size_t>(merged_count));
  std::int64_t last_batch = 0, first_ns = std::numeric_limits<std::int64_t>::max(), ground = 0;
  try {
    while (read.step()) {
      last_batch = read.i64(0);
      first_ns = std::min(first_ns, read.i64(1));
      ground += read.i64(2);
      const std::vector<ColoredVoxel> block = decode_voxels(read.blob(3), impl_->where + ": voxels of node (" +
                                                                             std::to_string(key.x) + ", " +
                                                                             std::to_string(key.y) + ")");
      voxels.insert(voxels.end(), block.begin(), block.end());
    }
  } catch (const ParseError&) {
    read.reset();
    return 0;  // a damaged block stays as it is, for verify to report
  }
  read.reset();
  Statement& erase =
      impl_->cached("DELETE FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND batch BETWEEN ? AND ?");
  erase.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, first_batch).bind(4, through).run();
  Statement& insert = impl_->cached(
      "INSERT INTO voxel_blocks(node_x, node_y, batch, first_ns, count, ground, data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  const Blob data = encode_voxels(voxels);
  insert.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, last_batch).bind(4, first_ns);
  insert.bind(5, static_cast<std::int64_t>(voxels.size())).bind(6, ground).bind(7, data).run();
  return voxels.size();
}

void remove_map_files(const std::filesystem::path& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::filesystem::remove(path.string() + suffix, ec);
}

std::int64_t MapStore::last_voxel_ns_through(std::int64_t batch) const {
  Statement s = impl_->prepare("SELECT max(coalesce(last_voxel_ns, stamp_ns)) FROM batches WHERE idx <= ?");
  s.bind(1, batch);
  return s.step() && s.type(0) != SQLITE_NULL ? s.i64(0) : std::numeric_limits<std::int64_t>::min();
}

std::int64_t MapStore::next_batch_index() const { return impl_->scalar("SELECT max(idx) FROM batches", -1) + 1; }

std::vector<NodeKey> MapStore::node_keys() const {
  Statement s = impl_->prepare("SELECT DISTINCT node_x, node_y FROM voxel_blocks ORDER BY node_x, node_y");
  std::vector<NodeKey> keys;
  while (s.step()) keys.push_back({static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))});
  return keys;
}

std::vector<NodeKey> MapStore::ground_node_keys() const {
  Statement s = impl_->prepare("SELECT DISTINCT node_x, node_y FROM voxel_blocks WHERE ground > 0 ORDER BY node_x, node_y");
  std::vector<NodeKey> keys;
  while (s.step()) keys.push_back({static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))});
  return keys;
}

std::vector<ColoredVoxel> MapStore::voxels(NodeKey key, std::int64_t at_ns, std::int64_t max_batch) const {
  Statement s = impl_->prepare(
      "SELECT batch, data FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND first_ns <= ? AND batch <= ?"
      " ORDER BY batch");
  s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, at_ns).bind(4, max_batch);
  std::vector<ColoredVoxel> out;
  while (s.step()) {
    const std::vector<ColoredVoxel> block =
        decode_voxels(s.blob(1), impl_->where + ": voxels of node (" + std::to_string(key.x) + ", " +
                                     std::to_string(key.y) + ") in batch " + std::to_string(s.i64(0)));
    for (const ColoredVoxel& v : block) {
      if (v.stamp_ns <= at_ns) out.push_back(v);
    }
  }
  return out;
}

std::optional<Blob> MapStore::node_colors(NodeKey key) const {
  Statement s = impl_->prepare("SELECT data FROM node_colors WHERE node_x = ? AND node_y = ?");
  s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y});
  if (!s.step()) return std::nullopt;
  const auto b = s.blob(0);
  return Blob(b.begin(), b.end());
}

std::optional<StoredTexture> MapStore::texture(NodeKey key, std::int64_t at_ns) const {
  Statement s = impl_->prepare(
      "SELECT stamp_ns, revision, codec, data FROM textures WHERE node_x = ? AND node_y = ? AND stamp_ns <= ?"
      " ORDER BY stamp_ns DESC LIMIT 1");
  s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, at_ns);
  if (!s.step()) return std::nullopt;
  StoredTexture t;
  t.key = key;
  t.stamp_ns = s.i64(0);
  t.revision = static_cast<std::uint64_t>(s.i64(1));
  t.texels = decode_texture(s.blob(3), static_cast<TextureCodec>(s.i64(2)),
                            impl_->where + ": texture of node (" + std::to_string(key.x) + ", " + std::to_string(key.y) + ")");
  return t;
}

namespace {
BatchPose read_pose(const Statement& s) {
  BatchPose p;
  p.index = s.i64(0);
  p.stamp_ns = s.i64(1);
  p.session = s.i64(9);
  if (!s.null(2)) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(s.f64(2), s.f64(3), s.f64(4));
    T.linear() = Eigen::Quaterniond(s.f64(5), s.f64(6), s.f64(7), s.f64(8)).normalized().toRotationMatrix();
    p.T_world_lidar = T;
  }
  return p;
}
}  // namespace

std::vector<BatchPose> MapStore::trajectory() const {
  Statement s = impl_->prepare("SELECT idx, stamp_ns, px, py, pz, qw, qx, qy, qz, session FROM batches ORDER BY idx");
  std::vector<BatchPose> out;
  while (s.step()) out.push_back(read_pose(s));
  return out;
}

std::optional<BatchPose> MapStore::batch_at(std::int64_t at_ns) const {
  Statement s = impl_->prepare(
      "SELECT idx, stamp_ns, px, py, pz, qw, qx, qy, qz, session FROM batches WHERE stamp_ns <= ? ORDER BY stamp_ns DESC, idx DESC "
      "LIMIT 1");
  s.bind(1, at_ns);
  if (!s.step()) return std::nullopt;
  return read_pose(s);
}

MapInfo MapStore::info() const {
  MapInfo info;
  info.schema_version = static_cast<int>(impl_->scalar("PRAGMA user_version"));
  info.sessions = impl_->scalar("SELECT count(*) FROM sessions");
  info.batches = impl_->scalar("SELECT count(*) FROM batches");
  info.first_ns = impl_->scalar("SELECT min(stamp_ns) FROM batches");
  info.last_ns = impl_->scalar("SELECT max(stamp_ns) FROM batches");
  info.voxels = impl_->scalar("SELECT sum(count) FROM voxel_blocks");
  info.ground_voxels = impl_->scalar("SELECT sum(ground) FROM voxel_blocks");
  info.nodes = impl_->scalar("SELECT count(*) FROM (SELECT DISTINCT node_x, node_y FROM voxel_blocks)");
  info.textures = impl_->scalar("SELECT count(*) FROM (SELECT DISTINCT node_x, node_y FROM textures)");
  info.texture_versions = impl_->scalar("SELECT count(*) FROM textures");
  info.voxel_bytes = impl_->scalar("SELECT sum(length(data)) FROM voxel_blocks");
  info.color_bytes = impl_->scalar("SELECT sum(length(data)) FROM node_colors");
  const std::int64_t texture_bytes = impl_->scalar("SELECT sum(length(data)) FROM textures");
  info.latest_texture_bytes = impl_->scalar(
      "SELECT sum(length(t.data)) FROM textures t JOIN (SELECT node_x, node_y, max(valid_from_ns) AS v FROM textures"
      " GROUP BY node_x, node_y) l ON t.node_x = l.node_x AND t.node_y = l.node_y AND t.valid_from_ns = l.v");
  info.older_texture_bytes = texture_bytes - info.latest_texture_bytes;
  info.file_bytes = impl_->scalar("SELECT page_count * page_size FROM pragma_page_count(), pragma_page_size()");
  {
    Statement s = impl_->prepare("SELECT min(node_x), min(node_y), max(node_x), max(node_y) FROM voxel_blocks");
    if (s.step() && !s.null(0)) {
      info.min_node = {static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))};
      info.max_node = {static_cast<std::int32_t>(s.i64(2)), static_cast<std::int32_t>(s.i64(3))};
    }
  }
  std::optional<Eigen::Vector3d> last;
  std::int64_t session = -1;
  for (const BatchPose& p : trajectory()) {
    if (!p.T_world_lidar) continue;
    const Eigen::Vector3d t = p.T_world_lidar->translation();
    if (last && p.session == session) info.path_length_m += (t - *last).norm();  // sessions drive separately
    last = t;
    session = p.session;
  }
  info.anchor = anchor();
  return info;
}

VerifyReport MapStore::verify() const {
  VerifyReport report;
  {
    Statement s = impl_->prepare("PRAGMA integrity_check");
    while (s.step()) {
      const std::string line = s.text(0);
      if (line != "ok") report.problems.push_back("integrity_check: " + line);
    }
  }
  if (!report.ok()) return report;  // the rest would read damaged pages

  // Voxels, node by node (a key's node follows from the key): decodable, in their node, once.
  std::unordered_map<NodeKey, std::int64_t, NodeKeyHash> ground_by_node;
  for (const NodeKey& key : node_keys()) {
    const std::string name = "node (" + std::to_string(key.x) + ", " + std::to_string(key.y) + ")";
    std::vector<ColoredVoxel> voxels;
    try {
      voxels = this->voxels(key);
    } catch (const Error& e) {
      report.problems.push_back(e.what());
      continue;
    }
    std::vector<VoxelKey> keys;
    keys.reserve(voxels.size());
    std::int64_t ground = 0;
    for (const ColoredVoxel& v : voxels) {
      if (node_of(v.key) != key) {
        report.problems.push_back(name + ": holds voxel (" + std::to_string(v.key.x) + ", " + std::to_string(v.key.y) +
                                  ", " + std::to_string(v.key.z) + ") of another node");
      }
      keys.push_back(v.key);
      ground += v.cls == VoxelClass::kGround ? 1 : 0;
    }
    std::sort(keys.begin(), keys.end());
    const auto dup = std::adjacent_find(keys.begin(), keys.end());
    if (dup != keys.end()) {
      const auto count = keys.size() - static_cast<std::size_t>(std::unique(keys.begin(), keys.end()) - keys.begin());
      report.problems.push_back(name + ": " + std::to_string(count) + " duplicate voxel keys, e.g. (" +
                                std::to_string(dup->x) + ", " + std::to_string(dup->y) + ", " + std::to_string(dup->z) + ")");
    }
    report.voxels_checked += static_cast<std::int64_t>(voxels.size());
    ground_by_node[key] = ground;
  }

  // Textures: each decodes and belongs to a node with voxels; in a textured map every node with
  // ground has one.
  {
    Statement s = impl_->prepare("SELECT node_x, node_y, valid_from_ns, codec, data FROM textures");
    std::unordered_set<NodeKey, NodeKeyHash> textured;
    while (s.step()) {
      const NodeKey key{static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))};
      const std::string name = "texture of node (" + std::to_string(key.x) + ", " + std::to_string(key.y) + ") from " +
                               std::to_string(s.i64(2)) + " ns";
      try {
        decode_texture(s.blob(4), static_cast<TextureCodec>(s.i64(3)), name);
      } catch (const Error& e) {
        report.problems.push_back(e.what());
      }
      if (!ground_by_node.contains(key)) report.problems.push_back(name + ": its node has no voxels");
      textured.insert(key);
      ++report.textures_checked;
    }
    if (meta("textures") == "on") {
      std::size_t missing = 0;
      for (const auto& [key, ground] : ground_by_node) missing += ground > 0 && !textured.contains(key) ? 1U : 0U;
      if (missing > 0) report.problems.push_back(std::to_string(missing) + " nodes with ground have no texture");
    }
  }
  {
    Statement s = impl_->prepare("SELECT count(*) FROM node_colors c WHERE NOT EXISTS (SELECT 1 FROM voxel_blocks v"
                                 " WHERE v.node_x = c.node_x AND v.node_y = c.node_y)");
    if (s.step() && s.i64(0) > 0) report.problems.push_back(std::to_string(s.i64(0)) + " node colors without voxels");
  }
  {
    Statement s = impl_->prepare(
        "SELECT count(*) FROM batches a JOIN batches b ON b.idx = a.idx + 1 AND b.session = a.session"
        " WHERE b.stamp_ns < a.stamp_ns");
    if (s.step() && s.i64(0) > 0) report.problems.push_back(std::to_string(s.i64(0)) + " batches out of time order");
  }
  return report;
}

}  // namespace terrascope
