#include "core/geometry/pose_sanity.hpp"

#include <cmath>
#include <numbers>
#include <optional>

namespace terrascope {
namespace {

enum class Hypothesis { kTrueTrack, kSameGlitch, kNewGlitch };

// The nearer of the two hypotheses that fits; neither fitting opens a new glitch.
Hypothesis choose(bool true_fits, double true_deviation, bool glitch_fits, double glitch_deviation) {
  if (true_fits && (!glitch_fits || true_deviation <= glitch_deviation)) return Hypothesis::kTrueTrack;
  return glitch_fits ? Hypothesis::kSameGlitch : Hypothesis::kNewGlitch;
}

double wrap_angle(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

Eigen::Vector3d wrap_angles(const Eigen::Vector3d& a) {
  return {wrap_angle(a.x()), wrap_angle(a.y()), wrap_angle(a.z())};
}

Eigen::Vector3d attitude_of(const NavSample& n) { return {n.roll_rad, n.pitch_rad, n.yaw_rad}; }

// ENU, as the world frame (east, north, up).
Eigen::Vector3d reported_velocity(const NavSample& n) { return {n.vel_east_mps, n.vel_north_mps, n.vel_up_mps}; }

bool reports_velocity(const NavSample& n) { return reported_velocity(n) != Eigen::Vector3d::Zero(); }

bool finite(const NavSample& n, const Eigen::Vector3d& p) {
  return p.allFinite() && attitude_of(n).allFinite() && reported_velocity(n).allFinite();
}

}  // namespace

PoseSanity::PoseSanity(const PoseSanityConfig& config) : config_(config) {}

std::optional<Eigen::Vector3d> PoseSanity::track_velocity() const {
  if (track_.size() < 2) return std::nullopt;
  const double span_s = static_cast<double>(track_.back().stamp_ns - track_.front().stamp_ns) * 1e-9;
  return (track_.back().position_m - track_.front().position_m) / span_s;
}

void PoseSanity::add_to_track(std::int64_t stamp_ns, const Eigen::Vector3d& p) {
  track_.push_back({stamp_ns, p - position_.offset});
  const auto baseline_ns = static_cast<std::int64_t>(config_.velocity_baseline_s * 1e9);
  while (track_.size() > 2 && track_.front().stamp_ns < stamp_ns - baseline_ns) track_.pop_front();
}

void PoseSanity::update_position(const Eigen::Vector3d& p, const std::optional<Eigen::Vector3d>& velocity,
                                 double dt_s) {
  // Before the track has a velocity (the second sample), only the speed limit applies.
  const Eigen::Vector3d v = velocity.value_or(Eigen::Vector3d::Zero());
  const double max_step_m = config_.max_speed_mps * dt_s + config_.position_noise_m;
  const double tolerance_m = !velocity ? max_step_m
                                       : config_.position_noise_m + config_.max_velocity_disagreement_mps * dt_s +
                                             0.5 * config_.max_accel_mps2 * dt_s * dt_s;
  const auto fits = [&](const Eigen::Vector3d& from) {
    return (p - from - v * dt_s).norm() <= tolerance_m && (p - from).norm() <= max_step_m;
  };
  const Eigen::Vector3d from_true = previous_position_m_ - position_.offset;
  const Eigen::Vector3d& from_glitch = previous_position_m_;
  const Eigen::Vector3d deviation = p - from_true - v * dt_s;  // from the true track
  switch (choose(fits(from_true), deviation.norm(), position_.in_glitch && fits(from_glitch),
                 (p - from_glitch - v * dt_s).norm())) {
    case Hypothesis::kTrueTrack:
      position_ = {};
      break;
    case Hypothesis::kSameGlitch:
      break;
    case Hypothesis::kNewGlitch:
      position_ = {true, deviation};
      break;
  }
}

void PoseSanity::update_attitude(const Eigen::Vector3d& rpy, double dt_s) {
  const Eigen::Vector3d max_turn(config_.max_roll_rate_radps * dt_s, config_.max_pitch_rate_radps * dt_s,
                                 config_.max_yaw_rate_radps * dt_s);
  const auto fits = [&](const Eigen::Vector3d& turn) {
    return (turn.cwiseAbs().array() <= max_turn.array() + config_.attitude_noise_rad).all();
  };
  const Eigen::Vector3d previous = attitude_of(previous_);
  const Eigen::Vector3d from_true = wrap_angles(rpy - (previous - attitude_.offset));
  const Eigen::Vector3d from_glitch = wrap_angles(rpy - previous);
  switch (choose(fits(from_true), from_true.norm(), attitude_.in_glitch && fits(from_glitch), from_glitch.norm())) {
    case Hypothesis::kTrueTrack:
      attitude_ = {};
      break;
    case Hypothesis::kSameGlitch:
      break;
    case Hypothesis::kNewGlitch:
      attitude_ = {true, from_true};
      break;
  }
}

void PoseSanity::update_velocity(const NavSample& nav) {
  // The INS velocity against the GPS track's: the track's is the mean over its baseline, so
  // it lags by half the baseline, at most max_accel_mps2 × that.
  if (!reports_velocity(nav) || track_.size() < 2) {
    velocity_glitch_ = false;
    return;
  }
  const double span_s = static_cast<double>(track_.back().stamp_ns - track_.front().stamp_ns) * 1e-9;
  const double tolerance_mps = config_.max_velocity_disagreement_mps + 0.5 * config_.max_accel_mps2 * span_s;
  velocity_glitch_ = (reported_velocity(nav) - *track_velocity()).norm() > tolerance_mps;
  if (!velocity_glitch_) velocity_suspended_ = false;
}

void PoseSanity::resync() {
  // The glitch becomes the truth: move the recent track with it, so its velocity still holds.
  for (TrackPoint& t : track_) t.position_m += position_.offset;
  position_ = {};
  attitude_ = {};
  // An INS velocity that disagreed all along is not trusted until it agrees again.
  velocity_suspended_ = velocity_glitch_;
  velocity_glitch_ = false;
  ++resyncs_;
}

NavVerdict PoseSanity::check(const NavSample& nav, const Eigen::Vector3d& position_enu_m) {
  if (!finite(nav, position_enu_m)) {
    ++rejected_;
    return NavVerdict::kNotFinite;
  }
  if (started_ && nav.stamp_ns <= previous_.stamp_ns) {
    ++rejected_;
    return NavVerdict::kNotNewer;
  }
  const NavVerdict verdict = started_ ? judge(nav, position_enu_m) : NavVerdict::kAccepted;
  if (!started_) add_to_track(nav.stamp_ns, position_enu_m);
  started_ = true;
  previous_ = nav;
  previous_position_m_ = position_enu_m;
  ++(is_accepted(verdict) ? accepted_ : rejected_);
  return verdict;
}

NavVerdict PoseSanity::judge(const NavSample& nav, const Eigen::Vector3d& p) {
  // The elapsed time scales every limit, so the first sample after a dropout is judged
  // against what the vehicle could have done in the gap.
  const double dt_s = static_cast<double>(nav.stamp_ns - previous_.stamp_ns) * 1e-9;
  const bool was_in_glitch = in_glitch();
  update_position(p, track_velocity(), dt_s);
  update_attitude(attitude_of(nav), dt_s);
  add_to_track(nav.stamp_ns, p);
  update_velocity(nav);
  if (!in_glitch()) return NavVerdict::kAccepted;
  if (!was_in_glitch) glitch_since_ns_ = nav.stamp_ns;
  if (static_cast<double>(nav.stamp_ns - glitch_since_ns_) * 1e-9 >= config_.resync_after_s) {
    resync();
    return NavVerdict::kResynced;
  }
  if (position_.in_glitch) return NavVerdict::kPositionGlitch;
  return attitude_.in_glitch ? NavVerdict::kAttitudeGlitch : NavVerdict::kVelocityGlitch;
}

}  // namespace terrascope
