#include "sim/route.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/base/error.hpp"

namespace terrascope::sim {
namespace {

double wrap_pi(double a) {
  while (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  while (a < -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}

}  // namespace

Route::Route(const std::vector<Eigen::Vector2d>& w, double radius) {
  const std::size_t n = w.size();
  if (n < 3) throw ConfigError("route: a loop needs at least three waypoints");
  // For each corner i, the arc starts `cut` before it and ends `cut` after it.
  std::vector<double> turn(n), cut(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d in = (w[i] - w[(i + n - 1) % n]).normalized();
    const Eigen::Vector2d out = (w[(i + 1) % n] - w[i]).normalized();
    turn[i] = wrap_pi(std::atan2(out.y(), out.x()) - std::atan2(in.y(), in.x()));
    cut[i] = radius * std::tan(std::abs(turn[i]) / 2);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = w[i];
    const Eigen::Vector2d b = w[(i + 1) % n];
    const Eigen::Vector2d dir = (b - a).normalized();
    const double heading = std::atan2(dir.y(), dir.x());
    const double straight = (b - a).norm() - cut[i] - cut[(i + 1) % n];
    if (straight < 0) throw ConfigError("route: corner radius too large for a leg");
    pieces_.push_back({length_m_, straight, a + cut[i] * dir, heading, 0.0});
    length_m_ += straight;
    const double t = turn[(i + 1) % n];
    if (std::abs(t) > 1e-9) {
      const double arc = radius * std::abs(t);
      pieces_.push_back({length_m_, arc, b - cut[(i + 1) % n] * dir, heading, (t > 0 ? 1.0 : -1.0) / radius});
      length_m_ += arc;
    }
  }
}

RoutePose Route::at(double s) const {
  s = std::fmod(s, length_m_);
  if (s < 0) s += length_m_;
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), s, [](double v, const Piece& p) { return v < p.s0_m; });
  const Piece& p = *(it - 1);
  const double u = s - p.s0_m;
  RoutePose r;
  r.curvature_per_m = p.curvature_per_m;
  if (p.curvature_per_m == 0.0) {
    r.xy_m = p.start_m + u * Eigen::Vector2d(std::cos(p.heading0_rad), std::sin(p.heading0_rad));
    r.heading_rad = p.heading0_rad;
  } else {
    const double k = p.curvature_per_m;
    const double h = p.heading0_rad + k * u;
    r.xy_m = p.start_m + Eigen::Vector2d(std::sin(h) - std::sin(p.heading0_rad), std::cos(p.heading0_rad) - std::cos(h)) / k;
    r.heading_rad = wrap_pi(h);
  }
  return r;
}

}  // namespace terrascope::sim
