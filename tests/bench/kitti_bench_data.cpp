#include "kitti_bench_data.hpp"

#include <cstdlib>
#include <filesystem>

#include "core/logs/kitti_raw_reader.hpp"
#include "core/terrain/registration.hpp"

namespace terrascope::bench {

std::string kitti_bench_data_path() {
  if (const char* env = std::getenv("TERRASCOPE_KITTI_DRIVE")) return env;
  return std::string(TERRASCOPE_DATA_DIR) + "/kitti-raw-0013/2011_09_26/2011_09_26_drive_0013_sync";
}

const KittiBenchData* kitti_bench_data() {
  static const std::optional<KittiBenchData> data = []() -> std::optional<KittiBenchData> {
    if (!std::filesystem::is_directory(kitti_bench_data_path())) return std::nullopt;
    KittiRawReader reader(kitti_bench_data_path(), {.load_images = false});
    // The poses the registration stage would use: the trajectory at each sweep's time.
    Registration registration;
    KittiBenchData d;
    for (std::size_t i = 0; i < reader.size(); ++i) {
      SensorBatch b = reader.read(i);
      const BatchRegistration r = registration.process(b);
      if (!r.T_world_lidar) continue;
      d.total_points += b.lidar.points.size();
      d.sweeps.push_back({b.stamp_ns, std::move(b.lidar.points), *r.T_world_lidar});
    }
    return d;
  }();
  return data ? &*data : nullptr;
}

}  // namespace terrascope::bench
