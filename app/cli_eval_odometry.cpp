#include "app/cli_eval_odometry.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_enum_options.hpp"
#include "app/cli_output.hpp"
#include "core/eval/odometry_eval.hpp"
#include "core/geometry/pose.hpp"
#include "core/odometry/navigated_source.hpp"
#include "sim/drives.hpp"

namespace terrascope::cli {

void add_eval_odometry_command(CLI::App& app, EvalOdometryArgs& args) {
  CLI::App* cmd = app.add_subcommand("eval-odometry", "Score the sweeps' poses against the simulator's truth");
  cmd->add_option("--seconds", args.seconds, "Length of the drive in seconds")->check(CLI::PositiveNumber);
  cmd->add_option("--drive", args.drive, "default or hilly")->check(CLI::IsMember({"default", "hilly"}));
  cmd->add_option("--seed", args.seed, "World and navigation seed");
  cmd->add_option("--robot-speed", args.speed_mps, "Route speed in m/s (default: the drive's)")->check(CLI::Range(0.5, 20.0));
  add_enum_option(*cmd, "--nav", args.nav,
                  {{"ins", sim::NavKind::kIns}, {"gprmc", sim::NavKind::kGprmc}, {"none", sim::NavKind::kNone}},
                  "What the simulated robot navigates with: ins (GPS/IMU at 100 Hz), gprmc (GPS fixes only) or none "
                  "(the default)");
  cmd->add_option("--gnss-rate", args.gnss_rate_hz, "gprmc: fixes a second")->check(CLI::Range(0.1, 20.0));
  cmd->add_option("--gnss-sigma", args.gnss_sigma_m, "gprmc: the fixes' noise (m, per horizontal axis)")
      ->check(CLI::Range(0.0, 50.0));
  cmd->add_option("--nav-glitches", args.glitches_per_min, "GPS position jumps (6 m, 1–3 s) per minute")
      ->check(CLI::Range(0.0, 30.0));
  add_navigation_option(*cmd, args.navigation);
  cmd->add_option("--json", args.json_path, "Also write the scores as JSON");
}

int run_eval_odometry(const EvalOdometryArgs& args) {
  sim::SimConfig config = *sim::standard_drive(args.drive, args.seed, args.seconds);
  config.render_cameras = false;
  config.nav_lookahead_s = 0.0;  // what a robot knows: nothing ahead
  if (args.speed_mps > 0.0) {
    config.vehicle.route_speed_mps = args.speed_mps;
    config.vehicle.max_speed_mps = std::max(config.vehicle.max_speed_mps, args.speed_mps);
  }
  config.nav.kind = args.nav;
  config.nav.gnss_rate_hz = args.gnss_rate_hz;
  config.nav.gnss_sigma_m = args.gnss_sigma_m;
  config.nav.jumps_per_min = args.glitches_per_min;
  sim::SimSource sim(config);
  odometry::NavigatedSource source(sim, args.navigation);
  const LocalTangentPlane world(config.anchor);
  const Eigen::Isometry3d T_imu_lidar = sim.rig()->T_imu_lidar;

  std::vector<Eigen::Isometry3d> estimated, truth;
  std::vector<std::int64_t> stamps;
  std::size_t degenerate = 0, unplaced = 0;
  for (std::size_t i = 0;; ++i) {
    std::optional<SensorBatch> batch = source.next(i);
    if (!batch) break;
    if (batch->nav.empty()) {
      ++unplaced;
      continue;
    }
    // The pose at the batch's time: its sample at (or nearest) that time.
    const NavSample* best = &batch->nav.front();
    for (const NavSample& n : batch->nav) {
      if (std::llabs(n.stamp_ns - batch->stamp_ns) < std::llabs(best->stamp_ns - batch->stamp_ns)) best = &n;
    }
    // In the frame the poses were made in (the odometry's anchor, or the simulator's world).
    const std::optional<LocalTangentPlane> made_in = source.world();
    estimated.push_back(pose_from_nav(*best, made_in ? *made_in : world) * T_imu_lidar);
    truth.push_back(sim.vehicle().T_world_imu(best->stamp_ns) * T_imu_lidar);
    stamps.push_back(best->stamp_ns);
    degenerate += batch->placement.degenerate ? 1U : 0U;
  }
  // Without any navigation the odometry's frame is its own (anchored at the Earth's origin): it is
  // laid onto the truth at the first pose, as the KITTI benchmark lays trajectories.
  if (!estimated.empty() && source.world() && args.nav == sim::NavKind::kNone) {
    const Eigen::Isometry3d align = truth.front() * estimated.front().inverse();
    for (Eigen::Isometry3d& T : estimated) T = align * T;
  } else if (source.world()) {
    // The odometry's anchor frame into the simulator's world.
    const Eigen::Vector3d origin = world.to_enu(source.world()->anchor());
    for (Eigen::Isometry3d& T : estimated) T.translation() += origin;
  }
  const OdometryScores s = score_odometry(estimated, truth);
  // Speed: the estimated and the true distance over each second.
  double speed_error_sum = 0.0;
  std::size_t speed_samples = 0;
  for (std::size_t i = 10; i < estimated.size(); i += 10) {
    const double dt = static_cast<double>(stamps[i] - stamps[i - 10]) * 1e-9;
    if (dt <= 0.0) continue;
    const double ve = (estimated[i].translation() - estimated[i - 10].translation()).norm() / dt;
    const double vt = (truth[i].translation() - truth[i - 10].translation()).norm() / dt;
    speed_error_sum += std::abs(ve - vt);
    ++speed_samples;
  }
  const double speed_error = speed_samples > 0 ? speed_error_sum / static_cast<double>(speed_samples) : 0.0;
  const odometry::NavigatorCounts c = source.counts();
  const odometry::FusionCounts f = source.fusion_counts();
  std::printf("drive %s, seed %llu, %.0f s, nav %s, navigation %s\n", args.drive.c_str(),
              static_cast<unsigned long long>(args.seed), args.seconds,
              args.nav == sim::NavKind::kIns ? "ins" : args.nav == sim::NavKind::kGprmc ? "gprmc" : "none",
              std::string(odometry::to_string(source.mode())).c_str());
  std::printf("  %zu sweeps placed (%zu not), path %.1f m; %zu segments of 100-400 m\n", s.poses, unplaced, s.path_m,
              s.segments);
  std::printf("  KITTI metric: translation %.3f %%, rotation %.4f deg/100 m\n", s.translation_percent,
              s.rotation_deg_per_100m);
  std::printf("  horizontal error: worst %.2f m (first half %.2f, second half %.2f), RMS %.2f m; end %.2f m\n",
              s.worst_horizontal_m, s.worst_horizontal_first_half_m, s.worst_horizontal_second_half_m, s.rms_horizontal_m,
              s.end_position_m);
  std::printf("  speed error (1 s windows): mean %.3f m/s\n", speed_error);
  std::printf("  odometry: %zu registered, %zu degenerate, %zu too few points, %zu failed; fusion: %zu fixes, %zu "
              "accepted, %zu rejected, %zu resyncs\n",
              c.registered, degenerate, c.too_few_points, c.failed, f.fixes, f.fixes_accepted, f.fixes_rejected, f.resyncs);
  if (!args.json_path.empty()) {
    nlohmann::json j = {{"drive", args.drive},
                        {"seed", args.seed},
                        {"seconds", args.seconds},
                        {"navigation", std::string(odometry::to_string(source.mode()))},
                        {"sweeps", s.poses},
                        {"path_m", s.path_m},
                        {"segments", s.segments},
                        {"translation_percent", s.translation_percent},
                        {"rotation_deg_per_100m", s.rotation_deg_per_100m},
                        {"worst_horizontal_m", s.worst_horizontal_m},
                        {"worst_horizontal_first_half_m", s.worst_horizontal_first_half_m},
                        {"worst_horizontal_second_half_m", s.worst_horizontal_second_half_m},
                        {"rms_horizontal_m", s.rms_horizontal_m},
                        {"end_position_m", s.end_position_m},
                        {"speed_error_mps", speed_error},
                        {"degenerate", degenerate},
                        {"fixes", f.fixes},
                        {"fixes_rejected", f.fixes_rejected}};
    write_text_file(args.json_path, j.dump(2));
  }
  return 0;
}

}  // namespace terrascope::cli
