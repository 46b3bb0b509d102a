#pragma once
// A closed drive route: straight legs between waypoints joined by circular arcs, addressed
// by arc length.

#include <vector>

#include <Eigen/Core>

namespace terrascope::sim {

struct RoutePose {
  Eigen::Vector2d xy_m;
  double heading_rad = 0.0;  // 0 = east, counter-clockwise
  double curvature_per_m = 0.0;
};

class Route {
 public:
  Route(const std::vector<Eigen::Vector2d>& waypoints, double corner_radius_m);

  double length_m() const { return length_m_; }
  RoutePose at(double s_m) const;  // wraps around the loop

 private:
  struct Piece {
    double s0_m;
    double length_m;
    Eigen::Vector2d start_m;
    double heading0_rad;
    double curvature_per_m;  // 0 for a straight
  };
  std::vector<Piece> pieces_;
  double length_m_ = 0.0;
};

}  // namespace terrascope::sim
