#pragma once
// The private half of core/store/map_store.hpp, included only by its .cpp files
// (map_store.cpp, map_store_write.cpp, map_store_read.cpp, map_store_verify.cpp): the SQLite
// statement wrapper and MapStore::Impl, the connection with the writer's state
// (docs/architecture.md §6; docs/style.md §7 keeps SQLite out of the public header).

#include <sqlite3.h>

#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/store/map_store.hpp"

namespace terrascope {
namespace map_store_detail {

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
    if (rc == SQLITE_IOERR) message += " (the disk may be full, a file-size limit reached, or the disk failing)";
    sqlite3_reset(stmt_);
    throw StoreError(message);
  }

  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string where_;
};

}  // namespace map_store_detail

struct MapStore::Impl {
  using Statement = map_store_detail::Statement;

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
      if (rc == SQLITE_IOERR) message += " (the disk may be full, a file-size limit reached, or the disk failing)";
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

  // Opening (map_store.cpp): the connection to the file at `path` in `mode`; the schema version
  // of a file that is a map this Terrascope reads (StoreError otherwise); the migration of an
  // older schema to kMapSchemaVersion.
  void open(const std::filesystem::path& path);
  std::int64_t schema_version() const;
  void migrate(std::int64_t version);
  void check_schema() const;  // StoreError when a table or column of the schema is missing

  // The steps of MapStore::write (map_store_write.cpp), each inside its transaction.
  void insert_batch(const StoreBatch& batch);        // the batch row
  void insert_voxel_blocks(const StoreBatch& batch);  // one block per node
  void queue_compactions(const StoreBatch& batch);
  // Takes merges from the queue until `budget_ms` is spent (at least one; a write that is no
  // batch takes all of them).
  void run_compactions(bool is_batch, double budget_ms, StoreWriteTimes& times);
  // Merges the node's newest blocks of batches up to `through` into one; returns the voxels
  // merged (0: nothing to merge).
  std::size_t compact_node(NodeKey key, std::int64_t through);
  void write_node_colors(const StoreBatch& batch);
  // The batch's textures; returns the nodes written.
  std::unordered_set<NodeKey, NodeKeyHash> write_textures(const StoreBatch& batch, const MapWriteConfig& config);
  // The blank texture of each new node of the batch that `written` does not hold.
  void write_blank_textures(const StoreBatch& batch, const std::unordered_set<NodeKey, NodeKeyHash>& written,
                            const MapWriteConfig& config);
  // One texture version: replaces the node's latest when that one began less than the
  // configured period before `stamp`, or starts a new one.
  void put_texture(NodeKey key, std::int64_t stamp, std::uint64_t revision, const Blob& data,
                   const MapWriteConfig& config);
};

}  // namespace terrascope
