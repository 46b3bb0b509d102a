#include "core/odometry/local_map.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "core/base/hash_mix.hpp"

namespace terrascope::odometry {
namespace {

constexpr std::int32_t kReach = 1 << 20;  // voxel indices within ±2^20 pack into 21 bits each

}  // namespace

LocalMap::LocalMap(const LocalMapConfig& config)
    : config_(config),
      inverse_voxel_(1.0 / config.voxel_size_m),
      max_points_(static_cast<std::size_t>(std::max(1, config.max_points_per_voxel))) {
  rebuild_table(1024);
}

std::optional<Eigen::Vector3i> voxel_index(const Eigen::Vector3d& p, double inverse_voxel) {
  const Eigen::Vector3d f = (p * inverse_voxel).array().floor();
  if (!f.allFinite() || f.cwiseAbs().maxCoeff() >= kReach) return std::nullopt;
  return f.cast<int>();
}

std::uint64_t pack_voxel(const Eigen::Vector3i& i) {
  const auto part = [](int v) { return static_cast<std::uint64_t>(v + kReach) & 0x1fffffULL; };
  return part(i.x()) | (part(i.y()) << 21) | (part(i.z()) << 42);
}

std::optional<Eigen::Vector3i> LocalMap::index_of(const Eigen::Vector3d& p) const {
  return voxel_index(p, inverse_voxel_);
}

std::uint32_t LocalMap::find(std::uint64_t key) const {
  for (std::uint64_t slot = mix64(key) & mask_;; slot = (slot + 1) & mask_) {
    const std::uint32_t v = table_[slot];
    if (v == kEmpty) return kEmpty;
    if (voxels_[v].key == key) return v;
  }
}

void LocalMap::insert_slot(std::uint64_t key, std::uint32_t voxel) {
  std::uint64_t slot = mix64(key) & mask_;
  while (table_[slot] != kEmpty) slot = (slot + 1) & mask_;
  table_[slot] = voxel;
}

void LocalMap::rebuild_table(std::size_t capacity) {
  std::size_t size = 1024;
  while (size < capacity) size *= 2;
  table_.assign(size, kEmpty);
  mask_ = size - 1;
  for (std::uint32_t v = 0; v < voxels_.size(); ++v) insert_slot(voxels_[v].key, v);
}

void LocalMap::add(std::span<const Eigen::Vector3d> points) {
  std::vector<std::uint32_t> touched;
  for (const Eigen::Vector3d& p : points) {
    const auto index = index_of(p);
    if (!index) continue;
    const std::uint64_t key = pack_voxel(*index);
    std::uint32_t v = find(key);
    if (v == kEmpty) {
      // Keep the table at most half full: probes stay short.
      if (2 * (voxels_.size() + 1) > table_.size()) rebuild_table(table_.size() * 2);
      v = static_cast<std::uint32_t>(voxels_.size());
      voxels_.push_back(Voxel{key, *index, 0});
      pool_.resize(pool_.size() + max_points_);
      insert_slot(key, v);
    }
    Voxel& voxel = voxels_[v];
    if (voxel.count >= max_points_) continue;
    const Eigen::Vector3d origin = index->cast<double>() * config_.voxel_size_m;
    pool_[static_cast<std::size_t>(v) * max_points_ + voxel.count] = (p - origin).cast<float>();
    if (voxel.count == voxel.fitted) touched.push_back(v);
    ++voxel.count;
  }
  // Each changed voxel's plane, fitted once per call.
  for (const std::uint32_t v : touched) {
    Voxel& voxel = voxels_[v];
    if (voxel.fitted == voxel.count) continue;
    voxel.fitted = voxel.count;
    const auto plane = fit(v);
    voxel.thinness = plane ? static_cast<float>(plane->thinness) : 0.0F;
    voxel.planarity = plane ? static_cast<float>(plane->planarity) : 0.0F;
    if (plane) voxel.normal = plane->normal.cast<float>();
  }
}

void LocalMap::remove_far_from(const Eigen::Vector3d& center) {
  const double r2 = config_.radius_m * config_.radius_m;
  const double half = 0.5 * config_.voxel_size_m;
  std::size_t kept = 0;
  for (std::size_t v = 0; v < voxels_.size(); ++v) {
    const Eigen::Vector3d c = voxels_[v].index.cast<double>() * config_.voxel_size_m + Eigen::Vector3d::Constant(half);
    if ((c - center).squaredNorm() > r2) continue;
    if (kept != v) {
      voxels_[kept] = voxels_[v];
      std::copy_n(pool_.begin() + static_cast<std::ptrdiff_t>(v * max_points_), max_points_,
                  pool_.begin() + static_cast<std::ptrdiff_t>(kept * max_points_));
    }
    ++kept;
  }
  if (kept == voxels_.size()) return;
  voxels_.resize(kept);
  pool_.resize(kept * max_points_);
  rebuild_table(2 * kept);
}

void LocalMap::clear() {
  voxels_.clear();
  pool_.clear();
  rebuild_table(1024);
}

std::optional<LocalMap::Neighbour> LocalMap::nearest(const Eigen::Vector3d& q, double max_distance_m) const {
  const auto index = index_of(q);
  if (!index) return std::nullopt;
  const double size = config_.voxel_size_m;
  // Where q lies in its voxel, as distances to the voxel's lower and upper faces per axis.
  const Eigen::Vector3d local = q - index->cast<double>() * size;
  double best = max_distance_m * max_distance_m;
  std::optional<Neighbour> out;
  // Its own voxel first, then the neighbours nearest first: the box distance bounds every
  // point in a voxel, so a neighbour farther than the best found is never opened.
  for (int pass = 0; pass < 4; ++pass) {  // pass = how many axes step out of q's voxel
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          if ((dx != 0) + (dy != 0) + (dz != 0) != pass) continue;
          const auto gap = [&](int d, int axis) {
            if (d < 0) return local[axis];
            if (d > 0) return size - local[axis];
            return 0.0;
          };
          const double gx = gap(dx, 0), gy = gap(dy, 1), gz = gap(dz, 2);
          if (gx * gx + gy * gy + gz * gz >= best) continue;
          const Eigen::Vector3i n = *index + Eigen::Vector3i(dx, dy, dz);
          const std::uint32_t v = find(pack_voxel(n));
          if (v == kEmpty) continue;
          const Eigen::Vector3f rel = (q - n.cast<double>() * size).cast<float>();
          const Eigen::Vector3f* pts = points_of(v);
          for (std::uint32_t k = 0; k < voxels_[v].count; ++k) {
            const double d2 = static_cast<double>((pts[k] - rel).squaredNorm());
            if (d2 < best) {
              best = d2;
              out = Neighbour{n.cast<double>() * size + pts[k].cast<double>(), d2, voxels_[v].normal,
                              voxels_[v].thinness, voxels_[v].planarity};
            }
          }
        }
      }
    }
  }
  return out;
}

std::optional<LocalPlane> LocalMap::plane_at(const Eigen::Vector3d& q) const {
  const auto index = index_of(q);
  if (!index) return std::nullopt;
  const std::uint32_t v = find(pack_voxel(*index));
  if (v == kEmpty) return std::nullopt;
  return fit(v);
}

std::optional<LocalPlane> LocalMap::fit(std::uint32_t v) const {
  if (voxels_[v].count < 5) return std::nullopt;
  const Eigen::Vector3i* index = &voxels_[v].index;
  const Eigen::Vector3f* pts = points_of(v);
  const std::uint32_t n = voxels_[v].count;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::uint32_t k = 0; k < n; ++k) mean += pts[k].cast<double>();
  mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::uint32_t k = 0; k < n; ++k) {
    const Eigen::Vector3d d = pts[k].cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  LocalPlane plane;
  plane.centroid = index->cast<double>() * config_.voxel_size_m + mean;
  plane.normal = eig.eigenvectors().col(0);
  // (λ_mid − λ_min) / λ_max: 1 for points spread evenly over a plane, 0 for a blob — and 0 for a
  // line too (one ring's arc across a voxel of ground), whose smallest axis is no normal at all.
  plane.planarity = lambda[2] > 0.0 ? (lambda[1] - lambda[0]) / lambda[2] : 0.0;
  plane.thinness = lambda[1] > 0.0 ? 1.0 - lambda[0] / lambda[1] : 0.0;
  return plane;
}

std::size_t LocalMap::point_count() const {
  std::size_t n = 0;
  for (const Voxel& v : voxels_) n += v.count;
  return n;
}

std::vector<Eigen::Vector3d> LocalMap::points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(point_count());
  for (std::uint32_t v = 0; v < voxels_.size(); ++v) {
    const Eigen::Vector3d origin = voxels_[v].index.cast<double>() * config_.voxel_size_m;
    for (std::uint32_t k = 0; k < voxels_[v].count; ++k) out.push_back(origin + points_of(v)[k].cast<double>());
  }
  return out;
}

}  // namespace terrascope::odometry
