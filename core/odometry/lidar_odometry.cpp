#include "core/odometry/lidar_odometry.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "core/base/hash_mix.hpp"

#include "core/odometry/point_icp.hpp"

namespace terrascope::odometry {
namespace {

LocalMapConfig map_config(const OdometryConfig& c) {
  return LocalMapConfig{.voxel_size_m = c.voxel_size_m, .max_points_per_voxel = c.max_points_per_voxel,
                        .radius_m = c.max_range_m};
}

// How far a pose error moves the points: its translation, and its rotation at the largest range.
double motion_size(const Eigen::Isometry3d& delta, double range_m) {
  const double theta = Eigen::AngleAxisd(delta.linear()).angle();
  return delta.translation().norm() + 2.0 * range_m * std::sin(0.5 * theta);
}

}  // namespace

std::string_view to_string(SweepStatus s) {
  switch (s) {
    case SweepStatus::kFirst: return "first sweep";
    case SweepStatus::kRegistered: return "registered";
    case SweepStatus::kDegenerate: return "degenerate";
    case SweepStatus::kTooFewPoints: return "too few points";
    case SweepStatus::kFailed: return "registration failed";
    case SweepStatus::kTimeNotIncreasing: return "time not increasing";
  }
  return "?";
}

std::vector<Eigen::Vector3d> voxel_downsample(std::span<const Eigen::Vector3d> points, double voxel_m) {
  std::vector<Eigen::Vector3d> out;
  std::size_t size = 1024;
  while (size < 2 * points.size()) size *= 2;
  const std::uint64_t mask = size - 1;
  std::vector<std::uint64_t> table(size, 0);  // 0: empty; keys are stored + 1
  const double inv = 1.0 / voxel_m;
  for (const Eigen::Vector3d& p : points) {
    const auto index = voxel_index(p, inv);
    if (!index) continue;
    const std::uint64_t key = pack_voxel(*index) + 1;
    for (std::uint64_t slot = mix64(key) & mask;; slot = (slot + 1) & mask) {
      if (table[slot] == key) break;
      if (table[slot] == 0) {
        table[slot] = key;
        out.push_back(p);
        break;
      }
    }
  }
  return out;
}

LidarOdometry::LidarOdometry(const OdometryConfig& config, const Eigen::Isometry3d& initial)
    : config_(config), map_(map_config(config)), pose_(initial) {}

double LidarOdometry::threshold() const {
  if (model_error_samples_ == 0) return config_.initial_threshold_m;
  const double sigma = std::sqrt(model_error_sse_ / static_cast<double>(model_error_samples_));
  return std::max(sigma, config_.min_threshold_m);
}

void LidarOdometry::learn_model_error(double model_error_m, double motion_m) {
  if (motion_m < config_.min_motion_m) return;
  model_error_sse_ += model_error_m * model_error_m;
  ++model_error_samples_;
}

LidarOdometry::Prepared LidarOdometry::prepare(const SweepInput& sweep, const Vector6d& velocity,
                                               std::int64_t to_ns) const {
  Prepared out;
  std::vector<Eigen::Vector3d> deskewed;
  deskewed.reserve(sweep.points.size());
  const double min2 = config_.min_range_m * config_.min_range_m;
  const double max2 = config_.max_range_m * config_.max_range_m;
  const auto take = [&](const LidarPoint& lp, const Eigen::Isometry3d* motion) {
    const Eigen::Vector3d p(lp.x_m, lp.y_m, lp.z_m);
    if (!p.allFinite()) return;
    const double r2 = p.squaredNorm();
    if (r2 < min2 || r2 > max2) return;
    deskewed.push_back(motion ? Eigen::Vector3d(*motion * p) : p);
  };
  const bool deskew = config_.deskew && !sweep.firings.empty() && velocity.allFinite() && velocity.norm() > 0.0;
  if (!deskew) {
    for (const LidarPoint& lp : sweep.points) take(lp, nullptr);
  } else {
    for (const FiringSpan& f : sweep.firings) {
      const double dt = static_cast<double>(f.stamp_ns - to_ns) * 1e-9;
      const Eigen::Isometry3d motion = exp_se3(velocity * dt);
      const std::size_t end = std::min<std::size_t>(f.end, sweep.points.size());
      for (std::size_t i = f.begin; i < end; ++i) take(sweep.points[i], &motion);
    }
  }
  out.points_in = deskewed.size();
  out.map_points = voxel_downsample(deskewed, config_.map_voxel_factor * config_.voxel_size_m);
  out.source_points = voxel_downsample(out.map_points, config_.registration_voxel_factor * config_.voxel_size_m);
  return out;
}

void LidarOdometry::check_degeneracy(const std::vector<Eigen::Vector3d>& source, const Eigen::Isometry3d& T,
                                     double max_distance, SweepQuality& quality) const {
  const std::size_t step = std::max<std::size_t>(1, source.size() / config_.max_planes_sampled);
  Eigen::Matrix3d normals = Eigen::Matrix3d::Zero();
  std::size_t planes = 0;
  for (std::size_t i = 0; i < source.size(); i += step) {
    const Eigen::Vector3d q = T * source[i];
    const auto nn = map_.nearest(q, max_distance);
    if (!nn) continue;
    const auto plane = map_.plane_at(nn->point);
    if (!plane || plane->planarity < 0.5) continue;
    normals += plane->normal * plane->normal.transpose();
    ++planes;
  }
  if (planes < 10) {
    quality.constraint = 0.0;
    return;
  }
  normals /= static_cast<double>(planes);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(normals);
  quality.constraint = std::max(0.0, eig.eigenvalues()[0]);
  quality.weakest_direction = eig.eigenvectors().col(0);
}

SweepEstimate LidarOdometry::process(const SweepInput& sweep) {
  SweepEstimate out;
  out.stamp_ns = sweep.stamp_ns;
  if (last_stamp_ns_ && sweep.stamp_ns <= *last_stamp_ns_) {
    out.status = SweepStatus::kTimeNotIncreasing;
    out.T_map_lidar = pose_;
    out.velocity = velocity_;
    return out;
  }
  // The sweep is registered at its middle firing's time: deskewed there, a wrong velocity bends
  // the sweep's two halves opposite ways instead of shifting it all one way — which, fed back
  // through the next velocity, would make the motion model oscillate.
  const std::int64_t mid_ns = sweep.firings.empty() ? sweep.stamp_ns : sweep.firings[sweep.firings.size() / 2].stamp_ns;
  const double dt = last_mid_ns_ ? static_cast<double>(mid_ns - *last_mid_ns_) * 1e-9 : 0.0;
  // The constant-velocity prediction, and the sweep deskewed by that velocity.
  const Eigen::Isometry3d predicted = pose_ * exp_se3(velocity_ * dt);
  const Prepared prepared = prepare(sweep, velocity_, mid_ns);
  out.quality.points_in = prepared.points_in;
  out.quality.points_used = prepared.source_points.size();
  out.velocity = velocity_;

  const auto commit = [&](const Eigen::Isometry3d& T, bool update_velocity) {
    if (update_velocity && dt > 0.0) velocity_ = log_se3(pose_.inverse() * T) / dt;
    pose_ = T;
    last_stamp_ns_ = sweep.stamp_ns;
    last_mid_ns_ = mid_ns;
    ++sweeps_;
    // The pose at the sweep's reference time, on the motion across it.
    out.T_map_lidar = T * exp_se3(velocity_ * (static_cast<double>(sweep.stamp_ns - mid_ns) * 1e-9));
    out.velocity = velocity_;
  };

  if (map_.empty()) {
    if (prepared.source_points.size() < config_.min_points) {
      out.status = SweepStatus::kTooFewPoints;
      commit(predicted, false);
      return out;
    }
    std::vector<Eigen::Vector3d> world(prepared.map_points.size());
    for (std::size_t i = 0; i < world.size(); ++i) world[i] = pose_ * prepared.map_points[i];
    map_.add(world);
    out.status = SweepStatus::kFirst;
    commit(pose_, false);
    return out;
  }
  if (prepared.source_points.size() < config_.min_points) {
    out.status = SweepStatus::kTooFewPoints;
    commit(predicted, false);
    return out;
  }

  const double sigma = threshold();
  const IcpOptions options{.max_distance_m = 3.0 * sigma, .kernel_m = sigma / 3.0,
                           .max_iterations = config_.max_iterations, .convergence = config_.convergence,
                           .plane_min_thinness = config_.plane_min_thinness,
                           .line_max_planarity = config_.line_max_planarity};
  const IcpResult icp = register_to_map(prepared.source_points, map_, predicted, options);
  out.quality.iterations = icp.iterations;
  out.quality.correspondences = icp.correspondences;
  out.quality.rms_residual_m = icp.rms_residual_m;
  out.quality.threshold_m = options.max_distance_m;
  const double inliers = static_cast<double>(icp.correspondences) / static_cast<double>(prepared.source_points.size());
  if (inliers < config_.min_inlier_fraction || !icp.T.matrix().allFinite()) {
    out.status = SweepStatus::kFailed;
    commit(predicted, false);
    return out;
  }
  Eigen::Isometry3d result = icp.T;
  check_degeneracy(prepared.source_points, result, options.max_distance_m, out.quality);
  out.status = SweepStatus::kRegistered;
  if (out.quality.constraint < config_.degenerate_below) {
    // Along the weak direction the points say nothing: keep the motion model's position there.
    const Eigen::Vector3d d = out.quality.weakest_direction;
    result.translation() += d * d.dot(predicted.translation() - result.translation());
    out.status = SweepStatus::kDegenerate;
  }
  const Eigen::Isometry3d deviation = predicted.inverse() * result;
  out.quality.model_error_m = motion_size(deviation, config_.max_range_m);
  learn_model_error(out.quality.model_error_m, motion_size(pose_.inverse() * result, config_.max_range_m));
  commit(result, true);
  std::vector<Eigen::Vector3d> world(prepared.map_points.size());
  for (std::size_t i = 0; i < world.size(); ++i) world[i] = result * prepared.map_points[i];
  map_.add(world);
  map_.remove_far_from(result.translation());
  return out;
}

}  // namespace terrascope::odometry
