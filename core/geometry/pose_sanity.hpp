#pragma once
// Sanity check of navigation samples before they become poses: GPS position jumps and IMU
// attitude spikes would smear every point registered with them across the map (the paper had
// to drop such data by hand). Each sample is compared with the one before it, in the local
// ENU frame, against what a vehicle can do in the elapsed time.
//
// A glitch is a step away from the true track, and its end a step back. So the check follows
// two hypotheses for the position and for the attitude while a glitch lasts: the sample is on
// the true track (the previous sample less the glitch's offset, moved on by the track's
// velocity), or it continues the glitch (the previous sample, moved on the same way). The
// nearer one within tolerance wins; a sample matching neither opens a new glitch. Where the INS
// reports a velocity, it must also agree with the GPS track's. A glitch that lasts
// `resync_after_s` is taken as the new truth (a resync), so that a permanent offset does not
// stop the mapping forever.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

#include <Eigen/Core>

#include "core/geometry/nav_sample.hpp"

namespace terrascope {

struct PoseSanityConfig {
  bool enabled = true;  // Registration passes every sample to the trajectory when false
  // Vehicle limits. A car on a road: KITTI drives at up to ~15 m/s; braking at 0.8 g.
  double max_speed_mps = 40.0;
  double max_accel_mps2 = 8.0;
  double max_roll_rate_radps = 1.0;
  double max_pitch_rate_radps = 1.0;
  double max_yaw_rate_radps = 1.5;
  // How far the velocity the INS reports may be from the GPS track's; also how fast the track
  // may stray from its own recent velocity.
  double max_velocity_disagreement_mps = 1.0;
  // Allowances for measurement noise, added to every comparison.
  double position_noise_m = 0.5;
  double attitude_noise_rad = 0.02;
  // The recent track whose end points give its velocity.
  double velocity_baseline_s = 0.2;
  // A glitch that lasts this long is accepted as the new track.
  double resync_after_s = 5.0;
};

enum class NavVerdict : std::uint8_t {
  kAccepted,
  kResynced,        // accepted: a glitch lasted resync_after_s and became the new track
  kPositionGlitch,  // rejected
  kAttitudeGlitch,  // rejected (the position was fine)
  kVelocityGlitch,  // rejected: the INS velocity disagrees with the GPS track
  kNotFinite,       // rejected; the state is unchanged
  kNotNewer,        // rejected: not after the previous sample; the state is unchanged
};

inline bool is_accepted(NavVerdict v) { return v == NavVerdict::kAccepted || v == NavVerdict::kResynced; }

class PoseSanity {
 public:
  explicit PoseSanity(const PoseSanityConfig& config = {});

  // Judges the next sample. `position_enu_m` is its position in the world frame (see
  // pose_from_nav); the INS velocity counts as reported unless all three components are
  // exactly zero (a source that does not fill them, such as the simulator).
  NavVerdict check(const NavSample& nav, const Eigen::Vector3d& position_enu_m);

  std::size_t accepted() const { return accepted_; }
  std::size_t rejected() const { return rejected_; }
  std::size_t resyncs() const { return resyncs_; }
  bool in_glitch() const {
    return position_.in_glitch || attitude_.in_glitch || (velocity_glitch_ && !velocity_suspended_);
  }

 private:
  struct Channel {
    bool in_glitch = false;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // glitch value minus true value
  };
  struct TrackPoint {
    std::int64_t stamp_ns;
    Eigen::Vector3d position_m;  // with the glitch offset removed
  };

  std::optional<Eigen::Vector3d> track_velocity() const;
  void add_to_track(std::int64_t stamp_ns, const Eigen::Vector3d& p);
  void update_position(const Eigen::Vector3d& p, const std::optional<Eigen::Vector3d>& velocity, double dt_s);
  void update_attitude(const Eigen::Vector3d& rpy, double dt_s);
  void update_velocity(const NavSample& nav);
  void resync();
  NavVerdict judge(const NavSample& nav, const Eigen::Vector3d& p);

  PoseSanityConfig config_;
  bool started_ = false;
  NavSample previous_;  // the last sample judged (accepted or not)
  Eigen::Vector3d previous_position_m_ = Eigen::Vector3d::Zero();
  Channel position_;
  Channel attitude_;
  bool velocity_glitch_ = false;      // the INS velocity disagrees with the GPS track
  bool velocity_suspended_ = false;   // ignored after a resync, until it agrees again
  std::int64_t glitch_since_ns_ = 0;  // the first sample of the current glitch
  std::deque<TrackPoint> track_;
  std::size_t accepted_ = 0;
  std::size_t rejected_ = 0;
  std::size_t resyncs_ = 0;
};

}  // namespace terrascope
