#pragma once
// The simulated robot as a source of SensorBatch objects: the vehicle drives the world, the
// HDL-32E's firings are encoded into genuine Velodyne data packets and decoded by the same
// VelodyneDecoder that reads real captures; the GPS/IMU and the cameras sample the same
// trajectory. Each batch comes with its ground truth.

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "core/sensors/batch_source.hpp"
#include "core/geometry/geodesy.hpp"
#include "sim/nav_sim.hpp"
#include "sim/sim_rig.hpp"
#include "sim/vehicle.hpp"
#include "sim/world.hpp"
#include "core/sensors/velodyne_decoder.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope::sim {

struct SimConfig {
  WorldConfig world;
  VehicleConfig vehicle;
  SimRigConfig rig;
  NavSimConfig nav;
  double corner_radius_m = 8.0;
  double duration_s = 60.0;
  bool render_cameras = true;
  double camera_rate_hz = 2.0;  // all three cameras; see the README for what fits in real time
  int render_threads = 2;
  // How far past its window a batch's nav_ahead reaches (the trajectory's smoothing half window
  // + 20 ms); 0: none (a robot on the network does not know its future).
  double nav_lookahead_s = 0.52;
  Geodetic anchor{37.5583, 126.9988, 40.0};  // the world origin on Earth (Dongguk University)
  std::int64_t start_stamp_ns = 1'767'225'600'000'000'000;  // 2026-01-01T00:00:00Z
};

// Ground truth of one batch, aligned with its LiDAR points.
struct SimTruth {
  std::vector<std::uint16_t> labels;         // SemanticKITTI class of each point
  std::vector<Eigen::Vector3f> points_m;     // the true world hit point of each point
  std::vector<NavGlitch> glitches;           // navigation glitches overlapping the batch
};

struct SimPacket {
  std::int64_t stamp_ns = 0;
  std::array<std::byte, velodyne::kDataPacketBytes> payload{};
};

class SimSource final : public BatchSource {
 public:
  explicit SimSource(SimConfig config, std::shared_ptr<const World> world = nullptr);

  std::string name() const override { return "sim"; }
  std::size_t size() const override;
  std::int64_t stamp_ns(std::size_t i) const override;
  // Batches are produced in order; asking for an earlier one restarts the drive.
  SensorBatch read(std::size_t i) override;
  std::shared_ptr<const RigCalibration> rig() const override { return rig_; }
  const Diagnostics& diagnostics() const override { return decoder_.diagnostics(); }

  const SimTruth& truth() const { return truth_; }                 // of the last batch read
  const std::vector<SimPacket>& packets() const { return packets_; }  // sent during the last read
  const World& world() const { return *world_; }
  const SimConfig& config() const { return config_; }
  Vehicle& vehicle() { return *vehicle_; }
  const LocalTangentPlane& world_frame() const { return world_frame_; }

 private:
  struct FiringTruth {
    std::uint16_t label;
    Eigen::Vector3f point_m;
  };
  void restart();
  SimPacket make_packet();
  std::vector<NavSample> nav_between(std::int64_t begin_ns, std::int64_t end_ns) const;
  std::vector<CameraImage> images_between(std::int64_t begin_ns, std::int64_t end_ns) const;

  SimConfig config_;
  std::shared_ptr<const World> world_;
  std::shared_ptr<const RigCalibration> rig_;
  LocalTangentPlane world_frame_;
  NavSimulator nav_;
  std::unique_ptr<Vehicle> vehicle_;
  VelodyneDecoder decoder_;
  std::deque<FiringTruth> pending_truth_;
  std::int64_t next_packet_ = 0;
  std::size_t next_batch_ = 0;
  std::int64_t next_sweep_start_ns_ = 0;
  SimTruth truth_;
  std::vector<SimPacket> packets_;
};

}  // namespace terrascope::sim
