#include "core/odometry/point_icp.hpp"

#include <cmath>

#include <Eigen/Cholesky>

#include "core/odometry/se3.hpp"

namespace terrascope::odometry {

IcpResult register_to_map(const std::vector<Eigen::Vector3d>& source, const LocalMap& map,
                          const Eigen::Isometry3d& initial, const IcpOptions& options) {
  IcpResult out;
  out.T = initial;
  const double kappa = options.kernel_m;
  for (int it = 0; it < options.max_iterations; ++it) {
    Matrix6d H = Matrix6d::Zero();
    Vector6d b = Vector6d::Zero();
    std::size_t matched = 0;
    double sse = 0.0;
    for (const Eigen::Vector3d& p : source) {
      const Eigen::Vector3d q = out.T * p;
      const auto nn = map.nearest(q, options.max_distance_m);
      if (!nn) continue;
      const Eigen::Vector3d r = q - nn->point;
      const bool thin = static_cast<double>(nn->thinness) >= options.plane_min_thinness;
      if (thin && static_cast<double>(nn->planarity) < options.line_max_planarity) continue;
      if (thin) {
        // r = nᵀ(q − p): J = [nᵀ  (q × n)ᵀ] under T ← exp(δ)·T, δ = (t, ω).
        const Eigen::Vector3d n = nn->normal.cast<double>();
        const double e = n.dot(r);
        const double r2 = e * e;
        const double denom = kappa + r2;
        const double w = kappa * kappa / (denom * denom);
        Vector6d J;
        J.head<3>() = n;
        J.tail<3>() = q.cross(n);
        H.noalias() += w * J * J.transpose();
        b.noalias() += w * J * e;
        sse += r2;
      } else {
        const double r2 = nn->distance_sq;
        const double denom = kappa + r2;
        const double w = kappa * kappa / (denom * denom);
        // J = [I  −[q]×]: the residual's change under T ← exp(δ)·T, δ = (t, ω).
        Eigen::Matrix<double, 3, 6> J;
        J.leftCols<3>().setIdentity();
        J.rightCols<3>() = -hat(q);
        H.noalias() += w * J.transpose() * J;
        b.noalias() += w * J.transpose() * r;
        sse += r2;
      }
      ++matched;
    }
    out.iterations = it + 1;
    out.correspondences = matched;
    out.rms_residual_m = matched > 0 ? std::sqrt(sse / static_cast<double>(matched)) : 0.0;
    if (matched < 6) return out;
    // A little damping: along a direction no surface constrains the step stays ~0 (the prediction).
    H.diagonal().array() += 1e-6 * (H.trace() / 6.0 + 1e-12);
    const Vector6d dx = H.ldlt().solve(-b);
    if (!dx.allFinite()) return out;
    out.T = exp_se3(dx) * out.T;
    if (dx.norm() < options.convergence) {
      out.converged = true;
      return out;
    }
  }
  return out;
}

}  // namespace terrascope::odometry
