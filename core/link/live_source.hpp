#pragma once
// The robot link as a BatchSource for the pipeline (live mode): batches in the order they are
// assembled, numbered as they come. A live source cannot go back: read(i) of a batch already
// handed out throws (the map file is where the past is).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/sensors/batch_source.hpp"
#include "core/link/robot_link.hpp"

namespace terrascope {

struct LiveSourceOptions {
  std::int64_t max_data_ns = 0;  // end once the batches span this much data time (0: never)
  // End when no batch has come for this long after the first one (0: never; a link outage
  // then simply waits for the robot).
  std::chrono::milliseconds idle_end{0};
  // Throw IoError (with what the link last reported) when no batch at all came for this long
  // (0: wait for ever).
  std::chrono::milliseconds first_batch_timeout{0};
  std::function<std::chrono::steady_clock::time_point()> clock;  // for idle_end; steady_clock by default
};

class LiveSource final : public BatchSource {
 public:
  LiveSource(RobotLink& link, LiveSourceOptions options = {});
  // Keeps the link alive as long as the source (the application shares it with its panels).
  LiveSource(std::shared_ptr<RobotLink> link, LiveSourceOptions options = {});

  std::string name() const override { return "live " + link_.config().robot_host; }
  std::size_t size() const override { return stamps_.size(); }
  std::int64_t stamp_ns(std::size_t i) const override { return stamps_.at(i); }
  SensorBatch read(std::size_t i) override;  // throws Error: no random access
  std::shared_ptr<const RigCalibration> rig() const override;
  const Diagnostics& diagnostics() const override { return diagnostics_; }
  std::optional<SensorBatch> next(std::size_t i) override;
  void interrupt() override { interrupted_.store(true); }
  // Batches not later than the one before (the sensor's clock went back), dropped: a map's
  // batches are in time order.
  std::size_t batches_out_of_order() const { return out_of_order_; }

 private:
  std::shared_ptr<RobotLink> owned_;
  RobotLink& link_;
  LiveSourceOptions options_;
  std::vector<std::int64_t> stamps_;
  Diagnostics diagnostics_;
  std::atomic<bool> interrupted_{false};
  bool ended_ = false;
  std::size_t out_of_order_ = 0;
};

}  // namespace terrascope
