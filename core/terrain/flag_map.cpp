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

// Eq. 1 relative to L_0 and already in voxel units, for the points of one pose:
// u = (R·p + L − L_0)/μ + (w, d, h), so that Eq. 2's floor(x'/μ + w) is a truncation of u.x and
// the window test is 0 ≤ u < 2w. FlagMap::insert's inner loops run on its inline members.
class WindowFrame {
 public:
  WindowFrame(const FlagMapConfig& config, const VoxelKey& center, const Eigen::Isometry3d& T_world_lidar)
      : mu_(config.voxel_size_m),
        nx_(2 * std::int64_t{config.half_extent_x}),
        ny_(2 * std::int64_t{config.half_extent_y}),
        nz_(2 * std::int64_t{config.half_extent_z}),
        ox_(floor_mod(center.x - config.half_extent_x, nx_)),
        oy_(floor_mod(center.y - config.half_extent_y, ny_)),
        oz_(floor_mod(center.z - config.half_extent_z, nz_)),
        k0_{static_cast<std::int32_t>(center.x - config.half_extent_x),
            static_cast<std::int32_t>(center.y - config.half_extent_y),
            static_cast<std::int32_t>(center.z - config.half_extent_z)} {
    const double inv_mu = 1.0 / mu_;
    const Eigen::Matrix3d A = T_world_lidar.linear() * inv_mu;
    const Eigen::Vector3d half(config.half_extent_x, config.half_extent_y, config.half_extent_z);
    const Eigen::Vector3d center_m(center.x * mu_, center.y * mu_, center.z * mu_);  // L_0
    const Eigen::Vector3d b = (T_world_lidar.translation() - center_m) * inv_mu + half;
    a00_ = A(0, 0), a01_ = A(0, 1), a02_ = A(0, 2), a10_ = A(1, 0), a11_ = A(1, 1), a12_ = A(1, 2);
    a20_ = A(2, 0), a21_ = A(2, 1), a22_ = A(2, 2), b0_ = b.x(), b1_ = b.y(), b2_ = b.z();
    L0_ = center_m - half * mu_;
  }

  struct Index {
    std::uint64_t v;  // the bit of the point's voxel (of voxel 0 when outside)
    bool inside;      // false outside the window or not finite
  };
  // Eq. 2 on the torus, branch-free.
  Index toroidal_index(const LidarPoint& q) const {
    const auto [ux, uy, uz] = to_window(q);
    // Written so that NaN fails the test too; outside points index voxel 0 and are flagged.
    const auto nx = static_cast<double>(nx_);
    const auto ny = static_cast<double>(ny_);
    const auto nz = static_cast<double>(nz_);
    const bool inside = ux >= 0.0 && ux < nx && uy >= 0.0 && uy < ny && uz >= 0.0 && uz < nz;
    std::int64_t tx = static_cast<std::int64_t>(inside ? ux : 0.0) + ox_;
    std::int64_t ty = static_cast<std::int64_t>(inside ? uy : 0.0) + oy_;
    std::int64_t tz = static_cast<std::int64_t>(inside ? uz : 0.0) + oz_;
    tx -= (tx >= nx_) ? nx_ : 0;
    ty -= (ty >= ny_) ? ny_ : 0;
    tz -= (tz >= nz_) ? nz_ : 0;
    return {static_cast<std::uint64_t>((ty * nx_ + tx) * nz_ + tz), inside};
  }

  // Appends the new voxel that point q (inside the window) opens, with its key, position and
  // intensity.
  NewVoxel& append(std::vector<NewVoxel>& out, const LidarPoint& q) const {
    const auto [ux, uy, uz] = to_window(q);
    NewVoxel& nv = out.emplace_back();
    nv.key = {k0_.x + static_cast<std::int32_t>(ux), k0_.y + static_cast<std::int32_t>(uy),
              k0_.z + static_cast<std::int32_t>(uz)};
    nv.x_m = static_cast<float>(L0_.x() + ux * mu_);
    nv.y_m = static_cast<float>(L0_.y() + uy * mu_);
    nv.z_m = static_cast<float>(L0_.z() + uz * mu_);
    nv.intensity = q.intensity;
    return nv;
  }

 private:
  struct WindowCoords {
    double x, y, z;
  };
  WindowCoords to_window(const LidarPoint& q) const {
    const auto px = static_cast<double>(q.x_m);
    const auto py = static_cast<double>(q.y_m);
    const auto pz = static_cast<double>(q.z_m);
    return {a00_ * px + a01_ * py + a02_ * pz + b0_, a10_ * px + a11_ * py + a12_ * pz + b1_,
            a20_ * px + a21_ * py + a22_ * pz + b2_};
  }

  double mu_;
  double a00_, a01_, a02_, a10_, a11_, a12_, a20_, a21_, a22_, b0_, b1_, b2_;
  std::int64_t nx_, ny_, nz_;  // 2w, 2d, 2h
  // Toroidal origin: window-local index i maps to (i + origin) mod n, with both terms in [0, n).
  std::int64_t ox_, oy_, oz_;
  VoxelKey k0_;         // the key of window-local index 0…
  Eigen::Vector3d L0_;  // …and its world position
};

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
  const WindowFrame f(config_, center_, T_world_lidar);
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
      const auto [v, inside] = f.toroidal_index(p[j]);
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
      NewVoxel& nv = f.append(out, p[j]);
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
