#include "core/terrain/registration.hpp"

#include <algorithm>
#include <chrono>

namespace terrascope {

std::string_view to_string(BatchRejection r) {
  switch (r) {
    case BatchRejection::kNone:
      return "none";
    case BatchRejection::kNavRejectedInWindow:
      return "navigation glitch during the sweep";
    case BatchRejection::kNavRejectedAcross:
      return "poses interpolate across a navigation glitch";
  }
  return "?";
}

Registration::Registration(const RegistrationConfig& config)
    : config_(config), flag_map_(config.flag_map), trajectory_(config.trajectory), sanity_(config.sanity) {
  if (config_.anchor) world_.emplace(*config_.anchor);
}

void Registration::ingest_nav(const std::vector<NavSample>& nav) {
  for (const NavSample& n : nav) {
    if (!world_) world_.emplace(Geodetic{n.lat_deg, n.lon_deg, n.alt_m});
    // Batches carry the samples on both sides of their window, so consecutive batches
    // overlap: a sample that is not newer than the last one seen was already judged.
    if (last_nav_stamp_ns_ && n.stamp_ns <= *last_nav_stamp_ns_) continue;
    last_nav_stamp_ns_ = n.stamp_ns;
    const Eigen::Isometry3d T_world_imu = pose_from_nav(n, *world_);
    if (!T_world_imu.matrix().allFinite()) {
      ++nav_rejected_;  // bad input, not a glitch: a gap in the trajectory
      continue;
    }
    if (config_.sanity.enabled) {
      const bool accepted = is_accepted(sanity_.check(n, T_world_imu.translation()));
      nav_verdicts_.push_back({n.stamp_ns, accepted});
      while (nav_verdicts_.front().stamp_ns < n.stamp_ns - config_.trajectory.keep_ns) nav_verdicts_.pop_front();
      if (!accepted) continue;
    }
    if (!trajectory_.append(n.stamp_ns, T_world_imu)) ++nav_rejected_;
  }
}

BatchRejection Registration::judge_window(std::int64_t first_ns, std::int64_t last_ns, std::int64_t horizon_ns) const {
  // The accepted samples the first and last firing interpolate between: the last one at or
  // before the first firing, and the first one at or after the last firing. Without one, the
  // trajectory extrapolates from the other side and the firing time itself bounds the span.
  const auto before_time = [](const NavVerdictAt& v, std::int64_t t) { return v.stamp_ns < t; };
  auto it = std::lower_bound(nav_verdicts_.begin(), nav_verdicts_.end(), first_ns + 1, before_time);
  std::int64_t span_begin_ns = first_ns;
  for (auto before = it; before != nav_verdicts_.begin();) {
    if ((--before)->accepted) {
      span_begin_ns = before->stamp_ns;
      break;
    }
  }
  // Rejected samples after the last firing count only when an accepted one follows them.
  BatchRejection worst = BatchRejection::kNone;
  bool rejected_after = false;
  it = std::lower_bound(nav_verdicts_.begin(), nav_verdicts_.end(), span_begin_ns + 1, before_time);
  for (; it != nav_verdicts_.end() && it->stamp_ns <= horizon_ns; ++it) {
    if (it->accepted) {
      if (rejected_after) return BatchRejection::kNavRejectedAcross;
      if (it->stamp_ns >= last_ns) break;  // the end of the span
    } else if (it->stamp_ns > last_ns) {
      rejected_after = true;
    } else if (it->stamp_ns >= first_ns) {
      return BatchRejection::kNavRejectedInWindow;
    } else {
      worst = BatchRejection::kNavRejectedAcross;
    }
  }
  return worst;
}

BatchRegistration Registration::process(const SensorBatch& batch) {
  const auto t0 = std::chrono::steady_clock::now();
  BatchRegistration out;
  out.index = batch.index;
  out.stamp_ns = batch.stamp_ns;
  out.points_sensed = batch.lidar.points.size();
  const FlagMapCounters before = flag_map_.counters();

  // 1. Navigation: sanity-check the samples and extend the trajectory with the good ones
  //    (geodetic → ENU, OXTS attitude).
  ingest_nav(batch.nav);
  ingest_nav(batch.nav_ahead);  // for the trajectory's smoothing only: judged below as unseen

  // 2. A batch whose poses span a navigation glitch registers nothing: its points would be
  //    smeared into the map.
  const auto& firings = batch.lidar.firings;
  const std::int64_t first_ns = firings.empty() ? batch.stamp_ns : firings.front().stamp_ns;
  const std::int64_t last_ns = firings.empty() ? batch.stamp_ns : firings.back().stamp_ns;
  std::int64_t horizon_ns = last_ns;  // the batch's own samples, not nav_ahead
  for (const NavSample& n : batch.nav) horizon_ns = std::max(horizon_ns, n.stamp_ns);
  out.rejection = judge_window(first_ns, last_ns, horizon_ns);
  if (out.rejection != BatchRejection::kNone) {
    out.rejected = true;
    out.points_rejected = out.points_sensed;
    ++batches_rejected_;
    out.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }
  const Eigen::Isometry3d T_imu_lidar = batch.rig ? batch.rig->T_imu_lidar : Eigen::Isometry3d::Identity();

  // 3. Window: recentre the flag map on the sensor when the shift policy says so.
  if (const auto T = trajectory_.pose_at(batch.stamp_ns)) {
    out.T_world_lidar = *T * T_imu_lidar;
    const Eigen::Vector3d sensor = out.T_world_lidar->translation();
    if (!centred_) {
      flag_map_.recenter(flag_map_.key_of(sensor));  // the first pose places the window
      centred_ = true;
      if (window_moved_) window_moved_(flag_map_, std::nullopt);
    } else {
      const VoxelKey previous = flag_map_.center();
      if (flag_map_.maybe_shift(sensor) && window_moved_) window_moved_(flag_map_, previous);
    }
  }

  // 4. Eq. 1 + Eq. 2 per firing: each firing takes the pose at its own time.
  const std::span<const LidarPoint> points(batch.lidar.points);
  for (const FiringSpan& f : batch.lidar.firings) {
    if (f.end > points.size() || f.begin > f.end) continue;
    const auto T = trajectory_.pose_at(f.stamp_ns);
    if (!T || !centred_) {
      out.points_without_pose += f.end - f.begin;
      continue;
    }
    flag_map_.insert(points.subspan(f.begin, f.end - f.begin), *T * T_imu_lidar, f.stamp_ns, out.voxels, f.begin);
  }
  const FlagMapCounters& after = flag_map_.counters();
  out.counters.points_seen = after.points_seen - before.points_seen;
  out.counters.points_outside = after.points_outside - before.points_outside;
  out.counters.new_voxels = after.new_voxels - before.new_voxels;
  out.counters.redundant = after.redundant - before.redundant;
  out.counters.shifts = after.shifts - before.shifts;
  out.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace terrascope
