#include "core/odometry/gnss_from_ins.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/base/hash_mix.hpp"
#include "core/geometry/geodesy.hpp"

namespace terrascope::odometry {
namespace {

// A standard normal value drawn from (seed, stamp, axis) alone (Box–Muller).
double normal(std::uint64_t seed, std::int64_t stamp_ns, std::uint64_t axis) {
  const std::uint64_t a = mix64(seed ^ mix64(static_cast<std::uint64_t>(stamp_ns) ^ mix64(axis * 2 + 1)));
  const std::uint64_t b = mix64(a + 0x9e3779b97f4a7c15ULL);
  const double u1 = (static_cast<double>(a >> 11) + 1.0) / 9007199254740993.0;  // (0, 1]
  const double u2 = static_cast<double>(b >> 11) / 9007199254740992.0;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace

std::int64_t median_spacing_ns(const std::vector<NavSample>& samples) {
  if (samples.size() < 2) return 0;
  std::vector<std::int64_t> gaps;
  for (std::size_t i = 1; i < samples.size(); ++i) gaps.push_back(samples[i].stamp_ns - samples[i - 1].stamp_ns);
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
  return std::max<std::int64_t>(0, gaps[gaps.size() / 2]);
}

void degrade_to_gnss(std::vector<NavSample>& samples, const GnssFromIns& options, std::int64_t ins_period_ns) {
  if (options.rate_hz <= 0.0) return;
  const auto period = static_cast<std::int64_t>(std::llround(1e9 / options.rate_hz));
  std::vector<NavSample> out;
  for (const NavSample& s : samples) {
    const std::int64_t phase = ((s.stamp_ns % period) + period) % period;
    if (ins_period_ns > 0 && phase >= ins_period_ns) continue;
    NavSample fix;
    fix.stamp_ns = s.stamp_ns;
    fix.content = nav_content::kHorizontal | nav_content::kAltitude;
    fix.pos_accuracy_m = options.sigma_m;
    fix.num_satellites = s.num_satellites;
    fix.position_mode = 1;
    // The noise in metres east, north and up, turned back into degrees and metres of height.
    const double east = options.sigma_m * normal(options.seed, s.stamp_ns, 0);
    const double north = options.sigma_m * normal(options.seed, s.stamp_ns, 1);
    const double up = options.sigma_m * normal(options.seed, s.stamp_ns, 2);
    const LocalTangentPlane here(Geodetic{s.lat_deg, s.lon_deg, s.alt_m});
    const Geodetic g = here.to_geodetic(Eigen::Vector3d(east, north, up));
    fix.lat_deg = g.lat_deg;
    fix.lon_deg = g.lon_deg;
    fix.alt_m = g.alt_m;
    out.push_back(fix);
  }
  samples = std::move(out);
}

}  // namespace terrascope::odometry
