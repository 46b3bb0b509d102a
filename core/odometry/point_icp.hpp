#pragma once
// ICP against the local map: Gauss–Newton on Σ ρ(r²) over each point's nearest map point q
// within the threshold, ρ the Geman–McClure kernel of width `kernel_m` (weight κ² / (κ + r²)²
// with κ = kernel_m, as KISS-ICP weighs it). r is the point-to-point distance |T·p − q|, or
// where q's voxel is thin (thinness ≥ plane_min_thinness: local_map.hpp) the distance to its plane,
// nᵀ(T·p − q): on the ground and walls that fill most sweeps a point may slide along the
// surface it lies on, so the fit converges in a few iterations instead of dragging the sparse
// samples of a plane over each other, and a direction no surface faces stays where the
// prediction put it.

#include <cstddef>
#include <vector>

#include <Eigen/Geometry>

#include "core/odometry/local_map.hpp"

namespace terrascope::odometry {

struct IcpOptions {
  double max_distance_m = 1.0;  // correspondences farther than this are not made
  double kernel_m = 0.3;
  int max_iterations = 60;
  double convergence = 1e-4;
  double plane_min_thinness = 0.7;  // above 1: point-to-point everywhere (KISS-ICP's)
  // A thin voxel less planar than this is a line (one ring's arc): no correspondence at all.
  double line_max_planarity = -1.0;
};

struct IcpResult {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  int iterations = 0;
  std::size_t correspondences = 0;  // at the last iteration
  double rms_residual_m = 0.0;
  bool converged = false;
};

// Registers `source` (in the LiDAR frame) against `map`, starting from `initial` (map ← LiDAR).
IcpResult register_to_map(const std::vector<Eigen::Vector3d>& source, const LocalMap& map,
                          const Eigen::Isometry3d& initial, const IcpOptions& options);

}  // namespace terrascope::odometry
