#include "core/terrain/flag_map.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string>

#include "core/base/error.hpp"

namespace terrascope {
namespace {

constexpr std::uint64_t kMaxBits = std::uint64_t{1} << 34;  // 2 GiB of flags

std::int64_t floor_mod(std::int64_t a, std::int64_t n) {
  const std::int64_t r = a % n;
  return r < 0 ? r + n : r;
}

// Calls fn(t_begin, t_end) for the toroidal index ranges covering keys [key_begin, key_end).
template <typename Fn>
void for_each_toroidal_range(std::int64_t key_begin, std::int64_t key_end, std::int64_t n, Fn fn) {
  if (key_end <= key_begin) return;
  if (key_end - key_begin >= n) {
    fn(std::int64_t{0}, n);
    return;
  }
  const std::int64_t t_begin = floor_mod(key_begin, n);
  const std::int64_t t_end = t_begin + (key_end - key_begin);
  if (t_end <= n) {
    fn(t_begin, t_end);
  } else {
    fn(t_begin, n);
    fn(std::int64_t{0}, t_end - n);
  }
}

// Keys of an axis that are in the old window [c − h, c + h) and not in the new one.
struct KeyRange {
  std::int64_t begin;
  std::int64_t end;
};
KeyRange leaving_keys(std::int64_t old_c, std::int64_t new_c, std::int64_t half) {
  if (new_c > old_c) return {old_c - half, std::min(new_c - half, old_c + half)};
  if (new_c < old_c) return {std::max(new_c + half, old_c - half), old_c + half};
  return {0, 0};
}

}  // namespace

void FlagMapConfig::validate() const {
  if (!(voxel_size_m > 0.0) || !std::isfinite(voxel_size_m)) {
    throw ConfigError("flag map: voxel_size_m must be positive, got " + std::to_string(voxel_size_m));
  }
  if (half_extent_x <= 0 || half_extent_y <= 0 || half_extent_z <= 0) {
    throw ConfigError("flag map: half extents must be positive");
  }
  const auto bits = std::uint64_t{8} * static_cast<std::uint64_t>(half_extent_x) *
                    static_cast<std::uint64_t>(half_extent_y) *
                    static_cast<std::uint64_t>(half_extent_z);
  if (bits > kMaxBits) {
    throw ConfigError("flag map: window of " + std::to_string(bits) + " voxels exceeds the limit of " +
                      std::to_string(kMaxBits));
  }
  const double min_xy_m = std::min(half_extent_x, half_extent_y) * voxel_size_m;
  if (!(shift_distance_xy_m > 0.0) || shift_distance_xy_m > min_xy_m) {
    throw ConfigError("flag map: shift_distance_xy_m must be in (0, " + std::to_string(min_xy_m) + "]");
  }
  if (!(shift_distance_z_m > 0.0) || shift_distance_z_m > half_extent_z * voxel_size_m) {
    throw ConfigError("flag map: shift_distance_z_m must be in (0, half height]");
  }
}

FlagMapCounters& FlagMapCounters::operator+=(const FlagMapCounters& o) {
  points_seen += o.points_seen;
  points_outside += o.points_outside;
  new_voxels += o.new_voxels;
  redundant += o.redundant;
  shifts += o.shifts;
  return *this;
}

FlagMap::FlagMap(const FlagMapConfig& config, const VoxelKey& center)
    : config_(config),
      center_(center),
      nx_(2 * std::int64_t{config.half_extent_x}),
      ny_(2 * std::int64_t{config.half_extent_y}),
      nz_(2 * std::int64_t{config.half_extent_z}) {
  config_.validate();
  bit_count_ = static_cast<std::uint64_t>(nx_ * ny_ * nz_);
  word_count_ = static_cast<std::size_t>((bit_count_ + 63) / 64);
  // Anonymous pages arrive zeroed and are only faulted in where the robot has been; huge
  // pages cut the fault count (a fresh 4 KiB page costs ~14 µs on our VMs, docs/toolchain.md).
  void* mem = mmap(nullptr, memory_bytes(), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                   -1, 0);
  if (mem == MAP_FAILED) {
    throw Error("flag map: cannot allocate " + std::to_string(memory_bytes()) + " bytes");
  }
  madvise(mem, memory_bytes(), MADV_HUGEPAGE);
  words_ = static_cast<std::uint64_t*>(mem);
}

FlagMap::~FlagMap() { munmap(words_, memory_bytes()); }

Eigen::Vector3d FlagMap::center_m() const {
  const double mu = config_.voxel_size_m;
  return {center_.x * mu, center_.y * mu, center_.z * mu};
}

VoxelKey FlagMap::key_of(const Eigen::Vector3d& p_world_m) const {
  // Saturates instead of overflowing: a wild position must not be undefined behaviour.
  constexpr double kLimit = 1 << 30;
  auto key = [&](double v) {
    const double s = std::floor(v / config_.voxel_size_m);
    return static_cast<std::int32_t>(std::isnan(s) ? 0.0 : std::clamp(s, -kLimit, kLimit));
  };
  return {key(p_world_m.x()), key(p_world_m.y()), key(p_world_m.z())};
}

std::optional<std::uint64_t> FlagMap::window_index(const Eigen::Vector3d& p_rel_m) const {
  const double inv_mu = 1.0 / config_.voxel_size_m;
  const double ux = p_rel_m.x() * inv_mu + config_.half_extent_x;
  const double uy = p_rel_m.y() * inv_mu + config_.half_extent_y;
  const double uz = p_rel_m.z() * inv_mu + config_.half_extent_z;
  const auto nx = static_cast<double>(nx_);
  const auto ny = static_cast<double>(ny_);
  const auto nz = static_cast<double>(nz_);
  if (!(ux >= 0.0 && ux < nx && uy >= 0.0 && uy < ny && uz >= 0.0 && uz < nz)) return std::nullopt;
  const auto ix = static_cast<std::uint64_t>(ux);  // truncation is floor for u ≥ 0
  const auto iy = static_cast<std::uint64_t>(uy);
  const auto iz = static_cast<std::uint64_t>(uz);
  return static_cast<std::uint64_t>(nx_ * nz_) * iy + static_cast<std::uint64_t>(nz_) * ix + iz;
}

bool FlagMap::in_window(const VoxelKey& k) const {
  const std::int64_t dx = std::int64_t{k.x} - center_.x + config_.half_extent_x;
  const std::int64_t dy = std::int64_t{k.y} - center_.y + config_.half_extent_y;
  const std::int64_t dz = std::int64_t{k.z} - center_.z + config_.half_extent_z;
  return dx >= 0 && dx < nx_ && dy >= 0 && dy < ny_ && dz >= 0 && dz < nz_;
}

std::uint64_t FlagMap::toroidal_index(const VoxelKey& k) const {
  const std::int64_t tx = floor_mod(k.x, nx_);
  const std::int64_t ty = floor_mod(k.y, ny_);
  const std::int64_t tz = floor_mod(k.z, nz_);
  return static_cast<std::uint64_t>((ty * nx_ + tx) * nz_ + tz);
}

bool FlagMap::test(const VoxelKey& k) const {
  if (!in_window(k)) return false;
  const std::uint64_t v = toroidal_index(k);
  return (words_[v >> 6] >> (v & 63)) & 1U;
}

bool FlagMap::test_and_set(const VoxelKey& k) {
  if (!in_window(k)) return false;
  const std::uint64_t v = toroidal_index(k);
  const std::uint64_t bit = std::uint64_t{1} << (v & 63);
  std::uint64_t& word = words_[v >> 6];
  if (word & bit) return false;
  word |= bit;
  dirty_ = true;
  return true;
}

void FlagMap::insert(std::span<const LidarPoint> points, const Eigen::Isometry3d& T_world_lidar,
                     std::int64_t stamp_ns, std::vector<NewVoxel>& out, std::uint32_t first_point_index) {
  // Eq. 1 relative to L_0 and already in voxel units: u = (R·p + L − L_0)/μ + (w, d, h), so
  // that Eq. 2's floor(x'/μ + w) is a truncation of u.x and the window test is 0 ≤ u < 2w.
  const double mu = config_.voxel_size_m;
  const double inv_mu = 1.0 / mu;
  const Eigen::Matrix3d A = T_world_lidar.linear() * inv_mu;
  const Eigen::Vector3d half(config_.half_extent_x, config_.half_extent_y, config_.half_extent_z);
  const Eigen::Vector3d b = (T_world_lidar.translation() - center_m()) * inv_mu + half;
  const double a00 = A(0, 0), a01 = A(0, 1), a02 = A(0, 2), a10 = A(1, 0), a11 = A(1, 1), a12 = A(1, 2);
  const double a20 = A(2, 0), a21 = A(2, 1), a22 = A(2, 2), b0 = b.x(), b1 = b.y(), b2 = b.z();
  const auto nx = static_cast<double>(nx_);
  const auto ny = static_cast<double>(ny_);
  const auto nz = static_cast<double>(nz_);
  // Toroidal origin: window-local index i maps to (i + origin) mod n, with both terms in [0, n).
  const std::int64_t ox = floor_mod(center_.x - config_.half_extent_x, nx_);
  const std::int64_t oy = floor_mod(center_.y - config_.half_extent_y, ny_);
  const std::int64_t oz = floor_mod(center_.z - config_.half_extent_z, nz_);
  const Eigen::Vector3d L0 = center_m() - half * mu;  // world position of local index 0
  const VoxelKey k0{static_cast<std::int32_t>(center_.x - config_.half_extent_x),
                    static_cast<std::int32_t>(center_.y - config_.half_extent_y),
                    static_cast<std::int32_t>(center_.z - config_.half_extent_z)};

  struct WindowCoords {
    double x, y, z;
  };
  auto to_window = [&](const LidarPoint& q) {
    const auto px = static_cast<double>(q.x_m);
    const auto py = static_cast<double>(q.y_m);
    const auto pz = static_cast<double>(q.z_m);
    return WindowCoords{a00 * px + a01 * py + a02 * pz + b0, a10 * px + a11 * py + a12 * pz + b1,
                        a20 * px + a21 * py + a22 * pz + b2};
  };

  // Two passes over blocks of points: the first computes every bit index branch-free and
  // prefetches its word, so that the cache misses of the second (test-and-set) overlap.
  constexpr std::size_t kBlock = 128;
  constexpr std::uint64_t kOutside = ~std::uint64_t{0};
  std::uint64_t index[kBlock];
  std::uint64_t outside = 0;
  std::uint64_t redundant = 0;
  std::uint64_t fresh = 0;
  for (std::size_t first = 0; first < points.size(); first += kBlock) {
    const std::size_t n = std::min(kBlock, points.size() - first);
    const LidarPoint* p = points.data() + first;
    for (std::size_t j = 0; j < n; ++j) {
      const auto [ux, uy, uz] = to_window(p[j]);
      // Written so that NaN fails the test too; outside points index voxel 0 and are flagged.
      const bool inside = ux >= 0.0 && ux < nx && uy >= 0.0 && uy < ny && uz >= 0.0 && uz < nz;
      std::int64_t tx = static_cast<std::int64_t>(inside ? ux : 0.0) + ox;
      std::int64_t ty = static_cast<std::int64_t>(inside ? uy : 0.0) + oy;
      std::int64_t tz = static_cast<std::int64_t>(inside ? uz : 0.0) + oz;
      tx -= (tx >= nx_) ? nx_ : 0;
      ty -= (ty >= ny_) ? ny_ : 0;
      tz -= (tz >= nz_) ? nz_ : 0;
      const auto v = static_cast<std::uint64_t>((ty * nx_ + tx) * nz_ + tz);
      __builtin_prefetch(words_ + (v >> 6), 1);
      index[j] = inside ? v : kOutside;
    }
    for (std::size_t j = 0; j < n; ++j) {
      const std::uint64_t v = index[j];
      if (v == kOutside) {
        ++outside;
        continue;
      }
      const std::uint64_t bit = std::uint64_t{1} << (v & 63);
      std::uint64_t& word = words_[v >> 6];
      if (word & bit) {
        ++redundant;
        continue;
      }
      word |= bit;
      ++fresh;
      // A new voxel (a minority of points): redo its transform for the key and position.
      const auto [ux, uy, uz] = to_window(p[j]);
      NewVoxel& nv = out.emplace_back();
      nv.key = {k0.x + static_cast<std::int32_t>(ux), k0.y + static_cast<std::int32_t>(uy),
                k0.z + static_cast<std::int32_t>(uz)};
      nv.x_m = static_cast<float>(L0.x() + ux * mu);
      nv.y_m = static_cast<float>(L0.y() + uy * mu);
      nv.z_m = static_cast<float>(L0.z() + uz * mu);
      nv.intensity = p[j].intensity;
      nv.point_index = first_point_index + static_cast<std::uint32_t>(first + j);
      nv.stamp_ns = stamp_ns;
    }
  }
  counters_.points_seen += points.size();
  counters_.points_outside += outside;
  counters_.redundant += redundant;
  counters_.new_voxels += fresh;
  dirty_ = dirty_ || fresh > 0;
}

void FlagMap::clear_bits(std::uint64_t begin, std::uint64_t end) {
  if (end <= begin) return;
  std::uint64_t first = begin >> 6;
  const std::uint64_t last = (end - 1) >> 6;
  const std::uint64_t head = ~std::uint64_t{0} << (begin & 63);
  const std::uint64_t tail = ~std::uint64_t{0} >> (63 - ((end - 1) & 63));
  if (first == last) {
    words_[first] &= ~(head & tail);
    return;
  }
  words_[first] &= ~head;
  words_[last] &= ~tail;
  ++first;
  if (last > first) std::memset(words_ + first, 0, (last - first) * sizeof(std::uint64_t));
}

void FlagMap::clear_x_slab(std::int64_t key_begin, std::int64_t key_end) {
  for_each_toroidal_range(key_begin, key_end, nx_, [&](std::int64_t tb, std::int64_t te) {
    for (std::int64_t ty = 0; ty < ny_; ++ty) {
      const auto row = static_cast<std::uint64_t>(ty * nx_ * nz_);
      clear_bits(row + static_cast<std::uint64_t>(tb * nz_), row + static_cast<std::uint64_t>(te * nz_));
    }
  });
}

void FlagMap::clear_y_slab(std::int64_t key_begin, std::int64_t key_end) {
  for_each_toroidal_range(key_begin, key_end, ny_, [&](std::int64_t tb, std::int64_t te) {
    clear_bits(static_cast<std::uint64_t>(tb * nx_ * nz_), static_cast<std::uint64_t>(te * nx_ * nz_));
  });
}

void FlagMap::clear_z_slab(std::int64_t key_begin, std::int64_t key_end) {
  for_each_toroidal_range(key_begin, key_end, nz_, [&](std::int64_t tb, std::int64_t te) {
    const std::int64_t columns = nx_ * ny_;
    for (std::int64_t c = 0; c < columns; ++c) {
      clear_bits(static_cast<std::uint64_t>(c * nz_ + tb), static_cast<std::uint64_t>(c * nz_ + te));
    }
  });
}

void FlagMap::recenter(const VoxelKey& new_center) {
  const KeyRange lx = leaving_keys(center_.x, new_center.x, config_.half_extent_x);
  const KeyRange ly = leaving_keys(center_.y, new_center.y, config_.half_extent_y);
  const KeyRange lz = leaving_keys(center_.z, new_center.z, config_.half_extent_z);
  // An untouched map has nothing to clear (and its pages have not been faulted in yet).
  const bool everything = !dirty_ || lx.end - lx.begin >= nx_ || ly.end - ly.begin >= ny_ || lz.end - lz.begin >= nz_;
  if (everything) {
    clear();
  } else {
    clear_x_slab(lx.begin, lx.end);
    clear_y_slab(ly.begin, ly.end);
    clear_z_slab(lz.begin, lz.end);
  }
  center_ = new_center;
}

bool FlagMap::maybe_shift(const Eigen::Vector3d& sensor_world_m) {
  const Eigen::Vector3d d = sensor_world_m - center_m();
  if (!d.allFinite()) return false;
  if (std::hypot(d.x(), d.y()) < config_.shift_distance_xy_m && std::abs(d.z()) < config_.shift_distance_z_m) {
    return false;
  }
  recenter(key_of(sensor_world_m));
  ++counters_.shifts;
  return true;
}

void FlagMap::clear() {
  if (dirty_) std::memset(words_, 0, memory_bytes());
  dirty_ = false;
}

std::uint64_t FlagMap::popcount() const {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < word_count_; ++i) n += static_cast<std::uint64_t>(std::popcount(words_[i]));
  return n;
}

}  // namespace terrascope
