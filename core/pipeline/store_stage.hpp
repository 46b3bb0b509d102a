#pragma once
// The store stage: writes each batch to the map file in one transaction (MapStore::write) and
// marks it committed, so that its report says it is durable and the pagers may read it back.

#include "core/pipeline/stage_queues.hpp"
#include "core/store/map_store.hpp"

namespace terrascope {

class StoreStage {
 public:
  StoreStage(MapStore& writer, StageShared& shared) : writer_(writer), shared_(shared) {}
  void run(WorkQueue& in, WorkQueue& out);

 private:
  MapStore& writer_;
  StageShared& shared_;
};

}  // namespace terrascope
