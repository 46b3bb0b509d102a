// The navigation sanity check: on hand-made sample streams, where every glitch has a known
// start and end and so each sample's verdict is known exactly; then in Registration, on the
// simulated robot's glitches (with their ground truth) and on the real KITTI drive.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/geometry/geodesy.hpp"
#include "core/logs/kitti_raw_reader.hpp"
#include "core/geometry/pose.hpp"
#include "core/geometry/pose_sanity.hpp"
#include "core/terrain/registration.hpp"
#include "sim/sim_source.hpp"
#include "tests/unit/test_data.hpp"

namespace terrascope {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Truth {
  Eigen::Vector3d position_m;
  double yaw_rad;
  Eigen::Vector3d velocity_mps;  // ENU
};

// A vehicle at `speed` on a circle of `radius_m` (a straight line east when radius is 0).
std::function<Truth(double)> circle(double speed_mps, double radius_m) {
  return [=](double t) {
    if (radius_m == 0.0) return Truth{{speed_mps * t, 0.0, 0.0}, 0.0, {speed_mps, 0.0, 0.0}};
    const double a = speed_mps * t / radius_m;
    return Truth{{radius_m * std::sin(a), radius_m * (1.0 - std::cos(a)), 0.0},
                 a,
                 {speed_mps * std::cos(a), speed_mps * std::sin(a), 0.0}};
  };
}

// Feeds samples at `rate_hz` through a PoseSanity; `edit` may alter (or drop) each one.
class SampleStream {
 public:
  explicit SampleStream(PoseSanityConfig config = {}) : sanity_(config) {}

  struct Options {
    double rate_hz = 100.0;
    double duration_s = 10.0;
    double position_sigma_m = 0.02;
    bool report_velocity = false;
  };

  // Returns the verdict of every sample fed, with its time.
  std::vector<std::pair<double, NavVerdict>> run(const std::function<Truth(double)>& truth, Options o,
                                                 const std::function<bool(double, NavSample&)>& edit = {}) {
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, o.position_sigma_m);
    std::vector<std::pair<double, NavVerdict>> out;
    const int n = static_cast<int>(std::lround(o.duration_s * o.rate_hz));
    for (int k = 0; k < n; ++k) {
      const double t = k / o.rate_hz;
      const Truth x = truth(t);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = attitude_from_oxts(0.0, 0.0, x.yaw_rad);
      T.translation() = x.position_m + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      NavSample s = nav_from_pose(kStartNs + static_cast<std::int64_t>(std::llround(t * 1e9)), T, world_);
      if (o.report_velocity) {
        s.vel_east_mps = x.velocity_mps.x();
        s.vel_north_mps = x.velocity_mps.y();
        s.vel_up_mps = 1e-3;  // a real INS is never exactly level
      }
      if (edit && !edit(t, s)) continue;
      out.emplace_back(t, sanity_.check(s, pose_from_nav(s, world_).translation()));
    }
    return out;
  }

  const PoseSanity& sanity() const { return sanity_; }

 private:
  static constexpr std::int64_t kStartNs = 1'317'000'000'000'000'000;
  LocalTangentPlane world_{Geodetic{49.0, 8.4, 110.0}};
  PoseSanity sanity_;
};

// Moves a sample `d_m` east in the world (at 49° N, 1° of longitude is 73.2 km).
void shift_east(NavSample& s, double d_m) { s.lon_deg += d_m / (111'320.0 * std::cos(49.0 * kDeg)); }

std::size_t count_rejected(const std::vector<std::pair<double, NavVerdict>>& v) {
  std::size_t n = 0;
  for (const auto& [t, verdict] : v) n += is_accepted(verdict) ? 0u : 1u;
  return n;
}

TEST(PoseSanity, CleanStraightDriveIsAccepted) {
  SampleStream s;
  const auto v = s.run(circle(10.0, 0.0), {});
  EXPECT_EQ(v.size(), 1000u);
  EXPECT_EQ(count_rejected(v), 0u);
  EXPECT_EQ(s.sanity().accepted(), 1000u);
}

TEST(PoseSanity, FastTurningCarAt10HzWithInsVelocityIsAccepted) {
  // KITTI-like: 10 Hz, 15 m/s on a 40 m radius (0.375 rad/s, 5.6 m/s² sideways).
  SampleStream s;
  const auto v = s.run(circle(15.0, 40.0), {.rate_hz = 10.0, .duration_s = 20.0, .report_velocity = true});
  EXPECT_EQ(count_rejected(v), 0u);
}

TEST(PoseSanity, PositionJumpIsRejectedAndTheSamplesAfterItAreAccepted) {
  SampleStream s;
  const auto v = s.run(circle(8.0, 0.0), {}, [](double t, NavSample& n) {
    if (t >= 2.0 && t < 4.0) shift_east(n, -6.0);  // 6 m back along the track
    return true;
  });
  for (const auto& [t, verdict] : v) {
    const bool in_jump = t >= 2.0 - 1e-9 && t < 4.0 - 1e-9;
    EXPECT_EQ(verdict, in_jump ? NavVerdict::kPositionGlitch : NavVerdict::kAccepted) << "t = " << t;
  }
  EXPECT_EQ(s.sanity().rejected(), 200u);
  EXPECT_EQ(s.sanity().resyncs(), 0u);
}

TEST(PoseSanity, AttitudeSpikeIsRejected) {
  SampleStream s;
  const auto v = s.run(circle(3.87, 8.0), {}, [](double t, NavSample& n) {
    if (t >= 3.0 - 1e-9 && t < 3.2 - 1e-9) n.yaw_rad += 5.0 * kDeg;  // the simulator's smallest spike
    return true;
  });
  for (const auto& [t, verdict] : v) {
    const bool in_spike = t >= 3.0 - 1e-9 && t < 3.2 - 1e-9;
    EXPECT_EQ(verdict, in_spike ? NavVerdict::kAttitudeGlitch : NavVerdict::kAccepted) << "t = " << t;
  }
  EXPECT_EQ(s.sanity().rejected(), 20u);
}

TEST(PoseSanity, SpikeInsideAJumpDoesNotEndTheJump) {
  SampleStream s;
  const auto v = s.run(circle(8.0, 0.0), {}, [](double t, NavSample& n) {
    if (t >= 2.0 - 1e-9 && t < 4.0 - 1e-9) shift_east(n, 6.0);
    if (t >= 3.0 - 1e-9 && t < 3.2 - 1e-9) n.yaw_rad -= 12.0 * kDeg;
    return true;
  });
  for (const auto& [t, verdict] : v) EXPECT_EQ(is_accepted(verdict), t < 2.0 - 1e-9 || t >= 4.0 - 1e-9) << "t = " << t;
}

TEST(PoseSanity, FirstSamplesAfterADropoutAreAccepted) {
  SampleStream s;
  // 2 s without samples on a turn: the vehicle moved 7.7 m and turned 55°.
  const auto v = s.run(circle(3.87, 8.0), {}, [](double t, NavSample&) { return t < 2.0 || t >= 4.0; });
  EXPECT_EQ(v.size(), 800u);
  EXPECT_EQ(count_rejected(v), 0u);
}

TEST(PoseSanity, JumpRightAfterADropoutIsStillRejected) {
  // A 6 m jump that starts with the first sample after a 0.5 s gap: 6 m is more than the
  // vehicle can stray from its velocity in 0.5 s (0.5 + 0.5 + 1 m).
  SampleStream s;
  const auto v = s.run(circle(8.0, 0.0), {}, [](double t, NavSample& n) {
    if (t >= 2.0 && t < 2.5) return false;
    if (t >= 2.5 - 1e-9 && t < 4.0 - 1e-9) shift_east(n, 6.0);
    return true;
  });
  for (const auto& [t, verdict] : v) EXPECT_EQ(is_accepted(verdict), t < 2.0 || t >= 4.0 - 1e-9) << "t = " << t;
}

TEST(PoseSanity, PermanentOffsetIsResyncedAfterTheConfiguredTime) {
  for (const double resync_s : {5.0, 2.0}) {
    SampleStream s(PoseSanityConfig{.resync_after_s = resync_s});
    const auto v = s.run(circle(5.0, 0.0), {.duration_s = 12.0}, [](double t, NavSample& n) {
      if (t >= 2.0 - 1e-9) shift_east(n, 6.0);
      return true;
    });
    for (const auto& [t, verdict] : v) {
      const bool at_resync = std::abs(t - (2.0 + resync_s)) < 1e-6;
      const NavVerdict expected = t < 2.0 - 1e-9              ? NavVerdict::kAccepted
                                  : t < 2.0 + resync_s - 1e-6 ? NavVerdict::kPositionGlitch
                                  : at_resync                 ? NavVerdict::kResynced
                                                              : NavVerdict::kAccepted;
      EXPECT_EQ(verdict, expected) << "t = " << t << ", resync after " << resync_s << " s";
    }
    EXPECT_EQ(s.sanity().resyncs(), 1u);
    EXPECT_EQ(s.sanity().rejected(), static_cast<std::size_t>(std::lround(resync_s * 100.0)));
  }
}

TEST(PoseSanity, GpsTrackThatDisagreesWithTheInsVelocityIsRejected) {
  // At 10 Hz and 10 m/s east, one sample whose INS velocity says 10 m/s west: 20 m/s from the
  // GPS track's, over the 1.8 m/s allowed (1 m/s, and 0.8 m/s for the track's 0.1 s lag).
  SampleStream s;
  const auto v = s.run(circle(10.0, 0.0), {.rate_hz = 10.0, .report_velocity = true}, [](double t, NavSample& n) {
    if (std::abs(t - 5.0) < 1e-6) n.vel_east_mps = -10.0;
    return true;
  });
  for (const auto& [t, verdict] : v) {
    EXPECT_EQ(verdict, std::abs(t - 5.0) < 1e-6 ? NavVerdict::kVelocityGlitch : NavVerdict::kAccepted) << "t = " << t;
  }
}

TEST(PoseSanity, NonFiniteAndRepeatedSamplesAreRejectedWithoutChangingTheState) {
  PoseSanity sanity;
  const LocalTangentPlane world(Geodetic{49.0, 8.4, 110.0});
  NavSample a;
  a.stamp_ns = 1'000'000'000;
  a.lat_deg = 49.0;
  a.lon_deg = 8.4;
  a.alt_m = 110.0;
  EXPECT_EQ(sanity.check(a, Eigen::Vector3d::Zero()), NavVerdict::kAccepted);
  NavSample bad = a;
  bad.stamp_ns += 10'000'000;
  bad.yaw_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sanity.check(bad, Eigen::Vector3d::Zero()), NavVerdict::kNotFinite);
  EXPECT_EQ(sanity.check(a, Eigen::Vector3d::Zero()), NavVerdict::kNotNewer);
  NavSample b = a;
  b.stamp_ns += 10'000'000;
  EXPECT_EQ(sanity.check(b, Eigen::Vector3d(0.01, 0.0, 0.0)), NavVerdict::kAccepted);
  EXPECT_EQ(sanity.rejected(), 2u);
  EXPECT_FALSE(sanity.in_glitch());
}

// --- In Registration, on the simulated robot -------------------------------------------------

constexpr std::int64_t kNavPeriodNs = 10'000'000;  // the simulator's 100 Hz
constexpr std::int64_t kFiringNs = 46'080;

struct SimRun {
  std::size_t batches = 0;
  std::size_t glitches = 0;  // jumps and spikes during the drive
  std::size_t dropouts = 0;
  std::size_t overlapping = 0;  // batches overlapping one
  std::size_t rejected = 0;
  std::size_t rejected_unexpected = 0;  // rejected, yet not within a sample period of a glitch
  std::size_t missed = 0;               // overlapping by a sample period or more, yet registered
  std::size_t edge_registered = 0;      // overlapping by less than a sample period, registered
  std::size_t edge_rejected = 0;        // rejected, within a sample period of a glitch but not on one
  std::size_t rejected_across = 0;      // rejected for samples just outside the window
  std::vector<double> residuals_m;      // registered voxel − true hit point
  double unchecked_worst_m = 0.0;       // the same drive with the sanity check disabled
  std::size_t samples_rejected = 0;     // Registration's counts
  std::size_t batches_rejected = 0;
  std::size_t resyncs = 0;
};

bool is_sample_glitch(const sim::NavGlitch& g) { return g.kind != sim::NavGlitchKind::kDropout; }

// Drives the simulator and registers every batch twice: with the sanity check and without.
SimRun drive(const sim::SimConfig& c) {
  static const auto world = std::make_shared<const sim::World>(sim::WorldConfig{});
  sim::SimSource source(c, world);
  SimRun run;
  Registration checked(RegistrationConfig{.anchor = c.anchor});  // the simulator's world frame
  Registration unchecked(RegistrationConfig{.sanity = {.enabled = false}, .anchor = c.anchor});
  const sim::NavSimulator nav(c.nav, source.world_frame(), c.start_stamp_ns);
  for (const sim::NavGlitch& g : nav.glitches_between(c.start_stamp_ns, source.stamp_ns(source.size()))) {
    ++(is_sample_glitch(g) ? run.glitches : run.dropouts);
  }
  for (std::size_t i = 0; i < source.size(); ++i) {
    const SensorBatch b = source.read(i);
    const sim::SimTruth& truth = source.truth();
    const BatchRegistration r = checked.process(b);
    const BatchRegistration u = unchecked.process(b);
    const std::int64_t begin = b.lidar.firings.front().stamp_ns;
    const std::int64_t end = b.lidar.firings.back().stamp_ns + kFiringNs;
    std::int64_t overlap_ns = 0;
    bool near = false;
    for (const sim::NavGlitch& g : truth.glitches) {
      if (!is_sample_glitch(g)) continue;
      overlap_ns = std::max(overlap_ns, std::min(g.end_ns, end) - std::max(g.begin_ns, begin));
      near = true;
    }
    for (const sim::NavGlitch& g : nav.glitches_between(begin - kNavPeriodNs, end + kNavPeriodNs))
      near = near || is_sample_glitch(g);
    ++run.batches;
    run.overlapping += overlap_ns > 0 ? 1 : 0;
    run.rejected += r.rejected ? 1 : 0;
    run.rejected_across += r.rejection == BatchRejection::kNavRejectedAcross ? 1 : 0;
    run.rejected_unexpected += r.rejected && !near ? 1 : 0;
    run.missed += !r.rejected && overlap_ns >= kNavPeriodNs ? 1 : 0;
    run.edge_registered += !r.rejected && overlap_ns > 0 && overlap_ns < kNavPeriodNs ? 1 : 0;
    run.edge_rejected += r.rejected && near && overlap_ns <= 0 ? 1 : 0;
    EXPECT_EQ(r.rejected, r.rejection != BatchRejection::kNone);
    EXPECT_EQ(r.points_rejected, r.rejected ? b.lidar.points.size() : 0u);
    EXPECT_TRUE(!r.rejected || r.voxels.empty());
    const auto residual = [&](const NewVoxel& v) {
      return (Eigen::Vector3f(v.x_m, v.y_m, v.z_m) - truth.points_m.at(v.point_index)).norm();
    };
    for (const NewVoxel& v : r.voxels) run.residuals_m.push_back(residual(v));
    if (overlap_ns > 0) {
      for (const NewVoxel& v : u.voxels) run.unchecked_worst_m = std::max<double>(run.unchecked_worst_m, residual(v));
    }
  }
  std::sort(run.residuals_m.begin(), run.residuals_m.end());
  run.samples_rejected = checked.nav_samples_rejected();
  run.batches_rejected = checked.batches_rejected();
  run.resyncs = checked.nav_resyncs();
  return run;
}

// The registered voxels are where the simulator's rays hit, up to its navigation noise: 2 cm
// east and north, 4 cm up (4.9 cm together), 0.03° of attitude (5 cm at 100 m).
void expect_voxels_on_the_true_hits(const SimRun& run) {
  ASSERT_GT(run.residuals_m.size(), 100'000u);
  EXPECT_LT(run.residuals_m[run.residuals_m.size() / 2], 0.06);
  EXPECT_LT(run.residuals_m[run.residuals_m.size() * 99 / 100], 0.15);
  EXPECT_LT(run.residuals_m.back(), 0.40);
}

sim::SimConfig forty_second_drive() {
  sim::SimConfig c;
  c.duration_s = 40.0;
  c.render_cameras = false;
  return c;
}

TEST(RegistrationSanity, EveryBatchOnASimulatedGlitchIsRejected) {
  sim::SimConfig c = forty_second_drive();
  c.nav.jumps_per_min = 6.0;
  c.nav.spikes_per_min = 9.0;
  const SimRun run = drive(c);
  std::printf(
      "sim: %zu glitches, %zu of %zu batches overlap one, %zu rejected (%zu across, %zu at an edge), "
      "%zu registered at an edge; samples rejected %zu; residual median %.3f p99 %.3f max %.3f m; "
      "unchecked worst %.2f m\n",
      run.glitches, run.overlapping, run.batches, run.rejected, run.rejected_across, run.edge_rejected,
      run.edge_registered, run.samples_rejected, run.residuals_m[run.residuals_m.size() / 2],
      run.residuals_m[run.residuals_m.size() * 99 / 100], run.residuals_m.back(), run.unchecked_worst_m);
  ASSERT_GE(run.glitches, 5u);
  EXPECT_EQ(run.missed, 0u);
  EXPECT_EQ(run.rejected_unexpected, 0u);
  EXPECT_EQ(run.rejected, run.batches_rejected);
  EXPECT_EQ(run.resyncs, 0u);  // every glitch ends within 3 s
  expect_voxels_on_the_true_hits(run);
  EXPECT_GT(run.unchecked_worst_m, 3.0);  // without the check, the glitches smear the map
}

TEST(RegistrationSanity, GlitchFreeSimulatedDriveRejectsNothing) {
  const SimRun run = drive(forty_second_drive());
  std::printf("sim without glitches: %zu batches, residual median %.3f p99 %.3f max %.3f m\n", run.batches,
              run.residuals_m[run.residuals_m.size() / 2], run.residuals_m[run.residuals_m.size() * 99 / 100],
              run.residuals_m.back());
  EXPECT_EQ(run.rejected, 0u);
  EXPECT_EQ(run.samples_rejected, 0u);
  EXPECT_EQ(run.batches_rejected, 0u);
  expect_voxels_on_the_true_hits(run);
}

TEST(RegistrationSanity, DropoutsAreNotGlitches) {
  // Gaps in the samples, not glitches of them: the first sample after each gap is accepted.
  sim::SimConfig c = forty_second_drive();
  c.duration_s = 20.0;
  c.nav.dropouts_per_min = 12.0;
  const SimRun run = drive(c);
  std::printf("sim with dropouts: %zu dropouts, residual p99 %.3f max %.3f m\n", run.dropouts,
              run.residuals_m[run.residuals_m.size() * 99 / 100], run.residuals_m.back());
  ASSERT_GE(run.dropouts, 2u);
  EXPECT_EQ(run.samples_rejected, 0u);
  EXPECT_EQ(run.batches_rejected, 0u);
}

TEST(RegistrationSanity, KittiDriveRegistersWithoutARejection) {
  TERRASCOPE_REQUIRE_KITTI(dir);
  KittiRawReader reader(dir, {.load_images = false});
  Registration reg;
  std::size_t voxels = 0;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const BatchRegistration r = reg.process(reader.read(i));
    EXPECT_FALSE(r.rejected) << "batch " << i << ": " << to_string(r.rejection);
    voxels += r.voxels.size();
  }
  EXPECT_EQ(reg.nav_samples_rejected(), 0u);
  EXPECT_EQ(reg.batches_rejected(), 0u);
  EXPECT_GT(voxels, 100'000u);
}

}  // namespace
}  // namespace terrascope
