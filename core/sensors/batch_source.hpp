#pragma once
// A recorded or generated source of SensorBatch objects with random access (log playback).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/base/error.hpp"
#include "core/sensors/sensor_batch.hpp"

namespace terrascope {

class BatchSource {
 public:
  virtual ~BatchSource() = default;

  virtual std::string name() const = 0;
  virtual std::size_t size() const = 0;
  virtual std::int64_t stamp_ns(std::size_t i) const = 0;
  virtual SensorBatch read(std::size_t i) = 0;
  virtual std::shared_ptr<const RigCalibration> rig() const = 0;
  virtual const Diagnostics& diagnostics() const = 0;

  // The pipeline reads batches in order through next(): a log's is read(i) while i < size(); a
  // live source's waits until batch i has arrived (its size() is what has arrived so far), and
  // gives nothing once the stream has ended or interrupt() was called (from any thread).
  virtual std::optional<SensorBatch> next(std::size_t i) {
    if (i >= size()) return std::nullopt;
    return read(i);
  }
  virtual void interrupt() {}
};

}  // namespace terrascope
