#pragma once
// A test fixture with an exact analytic ground truth (the simulator in core/sim/ is the
// realistic one): the synthetic drive, a vehicle with an HDL-32E-like LiDAR and GPS/IMU driving a
// loop (straights, two 180° turns, a ramp, a cross slope) through SyntheticScene. Every
// firing has its own time and is cast from the exact pose at that time, so it exercises
// per-firing poses and the LiDAR extrinsics on a turning drive. Deterministic for a seed.

#include <cstdint>
#include <memory>
#include <random>

#include <Eigen/Geometry>

#include "core/sensors/batch_source.hpp"
#include "core/geometry/geodesy.hpp"
#include "tests/support/synthetic_scene.hpp"

namespace terrascope {

struct SyntheticDriveConfig {
  double duration_s = 20.0;
  double speed_mps = 3.87;  // the paper's average speed
  double range_noise_m = 0.01;  // 1σ Gaussian noise on every range
  std::uint64_t seed = 1;
  double nav_rate_hz = 100.0;
  double imu_height_m = 0.5;  // above the ground under the vehicle origin
  Geodetic anchor{37.558, 126.998, 40.0};  // where the scene's ENU origin lies on Earth
  std::int64_t start_stamp_ns = 1'767'225'600'000'000'000;  // 2026-01-01T00:00:00Z
};

class SyntheticDrive final : public BatchSource {
 public:
  explicit SyntheticDrive(SyntheticDriveConfig config = {});

  std::string name() const override { return "synthetic"; }
  std::size_t size() const override;
  std::int64_t stamp_ns(std::size_t i) const override;
  SensorBatch read(std::size_t i) override;
  std::shared_ptr<const RigCalibration> rig() const override { return rig_; }
  const Diagnostics& diagnostics() const override { return diagnostics_; }

  // Ground truth.
  const SyntheticScene& scene() const { return scene_; }
  Eigen::Isometry3d T_world_imu(std::int64_t stamp_ns) const;
  double loop_length_m() const;
  const SyntheticDriveConfig& config() const { return config_; }

 private:
  NavSample nav_at(std::int64_t stamp_ns) const;

  SyntheticDriveConfig config_;
  SyntheticScene scene_;
  LocalTangentPlane world_;
  std::shared_ptr<const RigCalibration> rig_;
  Diagnostics diagnostics_;
};

}  // namespace terrascope
