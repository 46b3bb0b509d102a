#include "core/link/live_source.hpp"

namespace terrascope {

LiveSource::LiveSource(RobotLink& link, LiveSourceOptions options) : link_(link), options_(std::move(options)) {
  if (!options_.clock) options_.clock = [] { return std::chrono::steady_clock::now(); };
}

LiveSource::LiveSource(std::shared_ptr<RobotLink> link, LiveSourceOptions options)
    : LiveSource(*link, std::move(options)) {
  owned_ = std::move(link);
}

SensorBatch LiveSource::read(std::size_t i) {
  throw Error(name() + ": batch " + std::to_string(i) + " has gone by; a live source cannot go back");
}

std::shared_ptr<const RigCalibration> LiveSource::rig() const {
  auto r = link_.rig();
  return r ? r : std::make_shared<const RigCalibration>();
}

std::optional<SensorBatch> LiveSource::next(std::size_t i) {
  if (ended_ || i != stamps_.size()) return std::nullopt;
  const auto waiting_since = options_.clock();
  while (!interrupted_.load()) {
    std::optional<SensorBatch> b = link_.next_batch(std::chrono::milliseconds(100));
    if (!b) {
      if (options_.first_batch_timeout.count() > 0 && stamps_.empty() &&
          options_.clock() - waiting_since >= options_.first_batch_timeout) {
        const LinkHealth h = link_.health();
        throw IoError(name() + ": no batch from the robot in " +
                      std::to_string(options_.first_batch_timeout.count() / 1000) + " s (" +
                      std::to_string(h.lidar.received) + " LiDAR packets, " + std::to_string(h.nav.received) +
                      " navigation datagrams received; profile " + (h.profile_received ? "received" : "not received") +
                      (h.last_error.empty() ? std::string() : "; " + h.last_error) + ")");
      }
      if (options_.idle_end.count() > 0 && !stamps_.empty() && options_.clock() - waiting_since >= options_.idle_end) {
        break;
      }
      continue;
    }
    if (!stamps_.empty() && b->stamp_ns <= stamps_.back()) {  // the sensor's time went back: not mappable after the last
      ++out_of_order_;
      continue;
    }
    if (options_.max_data_ns > 0 && !stamps_.empty() && b->stamp_ns - stamps_.front() >= options_.max_data_ns) break;
    b->index = i;
    stamps_.push_back(b->stamp_ns);
    diagnostics_ = link_.diagnostics();
    return b;
  }
  ended_ = true;
  diagnostics_ = link_.diagnostics();
  return std::nullopt;
}

}  // namespace terrascope
