// Fuzz target: arbitrary bytes as a whole map file (mutated at any byte: SQLite's pages, the
// schema, the rows, the blobs — in the spirit of SQLite's own dbsqlfuzz), opened for viewing as
// `info`, `verify` and the viewer open it, and read through: every error is a terrascope::Error
// naming the file, never a crash, a hang or an allocation the file sizes.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/base/error.hpp"
#include "core/store/map_grid.hpp"
#include "core/store/map_store.hpp"
#include "core/store/terrain_at_time.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace terrascope;
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("terrascope-fuzz-map-" + std::to_string(::getpid()) + ".terrain");
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::filesystem::remove(path.string() + suffix);
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const MapStore store(path, MapOpen::kView);
    (void)store.info();
    (void)store.verify();
    (void)stored_grid(store);
    for (const NodeKey& key : store.node_keys()) {
      (void)store.voxels(key);
      (void)store.texture(key, INT64_MAX);
    }
    (void)store.trajectory();
  } catch (const Error&) {
    // a damaged map: reported, as it should be
  }
  return 0;
}
