#include "app/cli_eval_texture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "app/cli_output.hpp"
#include "app/cli_enum_options.hpp"
#include "core/pipeline/build_summary.hpp"
#include "sim/drives.hpp"
#include "sim/sim_camera.hpp"
#include "sim/world_layout.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
#include "core/eval/texture_eval.hpp"
#include "core/export/texture_image.hpp"
#include "core/export/top_view.hpp"
#include "gpu/texture_backend.hpp"

namespace terrascope::cli {

void add_eval_texture_command(CLI::App& app, EvalTextureArgs& args) {
  CLI::App* cmd = app.add_subcommand(
      "eval-texture", "Score the texture mesh and the color mesh against the simulator's true ground color");
  cmd->add_option("--seconds", args.seconds, "Length of the drive in seconds")->check(CLI::PositiveNumber);
  cmd->add_option("--drive", args.drive, "default or hilly")->check(CLI::IsMember({"default", "hilly"}));
  cmd->add_option("--seed", args.seed, "World and navigation seed");
  add_texture_option(*cmd, args.texture, "Painter: gl, cpu or auto", false);
  cmd->add_option("--stride", args.stride, "Score every N-th texel along x and y")->check(CLI::PositiveNumber);
  cmd->add_option("--nav-noise", args.nav_noise, "Scale the simulated GPS/IMU noise (1: the default, 0: none)")
      ->check(CLI::NonNegativeNumber);
  add_attitude_smoothing_option(*cmd, args.attitude_smoothing);
  cmd->add_option("--crop", args.crop_path, "Write the best-observed node side by side: texture | color mesh | truth");
  cmd->add_option("--json", args.json_path, "Also write the results as JSON");
}

namespace {

// Texture | color mesh | truth of one node, 512 px each, labelled.
cv::Mat side_by_side(const NodeTexture& texture, const NodeTexture& color_mesh, const GroundTruthColor& truth,
                     double node_m) {
  NodeTexture truth_texture(texture.key);
  const double texel_m = node_m / kTextureSide;
  for (int ty = 0; ty < kTextureSide; ++ty) {
    for (int tx = 0; tx < kTextureSide; ++tx) {
      const auto rgb = truth(texture.key.x * node_m + (tx + 0.5) * texel_m, texture.key.y * node_m + (ty + 0.5) * texel_m);
      truth_texture.texels[static_cast<std::size_t>(ty * kTextureSide + tx)] = pack_texel(255, rgb[0], rgb[1], rgb[2]);
    }
  }
  cv::Mat out(kTextureSide + 28, 3 * kTextureSide + 16, CV_8UC3, cv::Scalar(40, 40, 40));
  const char* labels[] = {"texture mesh (TDB)", "color mesh", "simulator truth"};
  const NodeTexture* panels[] = {&texture, &color_mesh, &truth_texture};
  for (int i = 0; i < 3; ++i) {
    const int x = i * (kTextureSide + 8);
    texture_image(*panels[i]).copyTo(out(cv::Rect(x, 28, kTextureSide, kTextureSide)));
    cv::putText(out, labels[i], {x + 4, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace

int run_eval_texture(const EvalTextureArgs& args) {
  sim::SimConfig config = *sim::standard_drive(args.drive, args.seed, args.seconds);
  config.nav.position_sigma_m *= args.nav_noise;
  config.nav.altitude_sigma_m *= args.nav_noise;
  config.nav.attitude_sigma_rad *= args.nav_noise;
  sim::SimSource source(config);
  PipelineConfig pipeline_config;
  pipeline_config.registration.anchor = config.anchor;  // map (x, y) = world (x, y), where the truth is
  pipeline_config.registration.trajectory.attitude_smoothing = args.attitude_smoothing;
  pipeline_config.make_painter = gpu::texture_painter_factory(
      args.texture, [](const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); });
  TerrainPipeline pipeline(source, pipeline_config);
  BuildSummary summary;
  const PipelineTotals totals = pipeline.run([&](const BatchReport& r) { summary.add(r); });
  summary.wall_s = totals.wall_s;

  const sim::World& world = source.world();
  // The truth of a texel is the mean color over its 2.5 cm square (3 × 3 samples, as the cameras
  // encode them): a texel holds one color for its square, and the ground's finest grain is
  // smaller than that. The crop shows the same.
  const double texel_m = kNodeCells * pipeline.terrain().mdb().config().cell_size_m / kTextureSide;
  const GroundTruthColor truth = [&world, texel_m](double x, double y) {
    std::array<double, 3> sum{};
    for (int j = -1; j <= 1; ++j) {
      for (int i = -1; i <= 1; ++i) {
        const cv::Vec3b bgr = sim::encode_pixel(world.ground_color(x + i * texel_m / 3.0, y + j * texel_m / 3.0));
        for (std::size_t c = 0; c < 3; ++c) sum[c] += bgr[static_cast<int>(2 - c)];
      }
    }
    std::array<std::uint8_t, 3> rgb{};
    for (std::size_t c = 0; c < 3; ++c) rgb[c] = static_cast<std::uint8_t>(std::lround(sum[c] / 9.0));
    return rgb;
  };
  const GroundMesh& mdb = pipeline.terrain().mdb();
  const TextureDatabase& tdb = pipeline.tdb();
  const GroundTruthCategory material = [&world](double x, double y) {
    return static_cast<int>(sim::ground_material(world.layout(), x, y));
  };
  std::vector<TextureScores> by_material;
  const TextureScores scores = evaluate_textures(tdb, mdb, truth, args.stride, material, &by_material);
  std::size_t observed = 0;
  const NodeTexture* best = nullptr;
  std::size_t best_observed = 0;
  for (const auto& [key, texture] : tdb.textures()) {
    const std::size_t n = observed_texels(texture);
    observed += n;
    if (n > best_observed) best = &texture, best_observed = n;
  }
  const std::size_t tdb_bytes = tdb.texel_bytes();
  const std::size_t image_bytes = pipeline.terrain().raw_image_bytes();
  const double ratio = image_bytes > 0 ? static_cast<double>(tdb_bytes) / static_cast<double>(image_bytes) : 0.0;

  // The mesh under the textures: its vertex heights against the true terrain (objects aside).
  double dz_sum = 0.0, dz2_sum = 0.0;
  std::size_t vertices = 0;
  for (const auto& [key, node] : mdb.nodes()) {
    const CellKey origin = first_cell(key);
    for (int i = 0; i < kNodeCellCount; ++i) {
      if (!node.measured(i)) continue;
      const Eigen::Vector2f xy = mdb.cell_center_m({origin.x + i % kNodeCells, origin.y + i / kNodeCells});
      const double dz = static_cast<double>(node.height_m[static_cast<std::size_t>(i)]) - world.ground_height_m(xy.x(), xy.y());
      if (std::abs(dz) > 0.5) continue;  // a vertex on an object (misclassified), not a height error
      dz_sum += dz, dz2_sum += dz * dz, ++vertices;
    }
  }
  const double dz_mean = vertices > 0 ? dz_sum / static_cast<double>(vertices) : 0.0;
  const double dz_rms = vertices > 0 ? std::sqrt(dz2_sum / static_cast<double>(vertices)) : 0.0;
  std::printf("drive %s, seed %llu, %.0f s, nav noise ×%.2f, painter %s\n", args.drive.c_str(),
              static_cast<unsigned long long>(args.seed), summary.log_duration_s, args.nav_noise, totals.painter.c_str());
  std::printf("  PSNR over %zu observed texels (every %d-th): texture mesh %.2f dB, color mesh %.2f dB (%+.2f dB)\n",
              scores.texels, args.stride, scores.texture_psnr_db(), scores.color_mesh_psnr_db(),
              scores.texture_psnr_db() - scores.color_mesh_psnr_db());
  nlohmann::json materials_json = nlohmann::json::object();
  for (std::size_t m = 0; m < by_material.size(); ++m) {
    const TextureScores& c = by_material[m];
    if (c.texels == 0) continue;
    const char* names[] = {"asphalt", "lane marking", "grass", "gravel"};  // the ground's materials
    const std::string name = m < std::size(names) ? names[m] : "material " + std::to_string(m);
    std::printf("    %-14s %9zu texels: texture %.2f dB, color mesh %.2f dB (%+.2f dB)\n", name.c_str(), c.texels,
                c.texture_psnr_db(), c.color_mesh_psnr_db(), c.texture_psnr_db() - c.color_mesh_psnr_db());
    materials_json[name] = {{"texels", c.texels},
                            {"texture_psnr_db", c.texture_psnr_db()},
                            {"color_mesh_psnr_db", c.color_mesh_psnr_db()}};
  }
  // Where the texture mesh gains: by the quality of the best view each texel had (closer,
  // more central, more frontal is higher; texel_view_quality()).
  const int quality_edges[] = {1, 25, 50, 75, 100, 256};
  const std::size_t bands = std::size(quality_edges) - 1;
  const GroundTruthCategory quality_band = [&tdb, texel_m, &quality_edges, bands](double x, double y) {
    const double node_m = texel_m * kTextureSide;
    const NodeKey k{static_cast<int>(std::floor(x / node_m)), static_cast<int>(std::floor(y / node_m))};
    const NodeTexture* t = tdb.find(k);
    if (t == nullptr) return 0;
    const int tx = std::clamp(static_cast<int>((x - k.x * node_m) / texel_m), 0, kTextureSide - 1);
    const int ty = std::clamp(static_cast<int>((y - k.y * node_m) / texel_m), 0, kTextureSide - 1);
    const int q = texel_quality(t->texels[static_cast<std::size_t>(ty * kTextureSide + tx)]);
    int band = 0;
    while (band + 1 < static_cast<int>(bands) && q >= quality_edges[band + 1]) ++band;
    return band;
  };
  std::vector<TextureScores> by_quality;
  evaluate_textures(tdb, mdb, truth, args.stride, quality_band, &by_quality);
  nlohmann::json quality_json = nlohmann::json::array();
  for (std::size_t b = 0; b < by_quality.size(); ++b) {
    const TextureScores& c = by_quality[b];
    if (c.texels == 0) continue;
    std::printf("    best view quality %3d–%3d %9zu texels: texture %.2f dB, color mesh %.2f dB (%+.2f dB)\n",
                quality_edges[b], quality_edges[b + 1] - 1, c.texels, c.texture_psnr_db(), c.color_mesh_psnr_db(),
                c.texture_psnr_db() - c.color_mesh_psnr_db());
    quality_json.push_back({{"quality_min", quality_edges[b]},
                            {"quality_max", quality_edges[b + 1] - 1},
                            {"texels", c.texels},
                            {"texture_psnr_db", c.texture_psnr_db()},
                            {"color_mesh_psnr_db", c.color_mesh_psnr_db()}});
  }
  std::printf("  MDB vertex height − true terrain height: mean %+.3f m, RMS %.3f m over %zu vertices\n", dz_mean,
              dz_rms, vertices);
  std::printf("  TDB %zu nodes, %.1f MB raw (%.1f %% of texels observed) for %.1f MB of camera images: %.1f %%\n",
              tdb.size(), static_cast<double>(tdb_bytes) / 1e6,
              tdb.size() > 0 ? 100.0 * static_cast<double>(observed) / (static_cast<double>(tdb.size()) * kTextureTexels) : 0.0,
              static_cast<double>(image_bytes) / 1e6, 100.0 * ratio);
  std::printf("  median ms per batch: texture %.2f, occlusion %.2f, visibility %.2f; wall %.1f s: %.2fx real time\n",
              median(summary.times.texture_ms), median(summary.times.occlusion_ms),
              median(summary.times.visibility_ms), summary.wall_s, summary.real_time_factor());

  if (!args.crop_path.empty() && best != nullptr) {
    const double node_m = kNodeCells * mdb.config().cell_size_m;
    write_top_view_png(args.crop_path, side_by_side(*best, color_mesh_texture(mdb, best->key), truth, node_m));
    std::printf("wrote %s (node %d, %d)\n", args.crop_path.c_str(), best->key.x, best->key.y);
  }
  if (!args.json_path.empty()) {
    const nlohmann::json j = {{"drive", args.drive},
                              {"seed", args.seed},
                              {"nav_noise", args.nav_noise},
                              {"seconds", summary.log_duration_s},
                              {"painter", totals.painter},
                              {"texels_scored", scores.texels},
                              {"texture_psnr_db", scores.texture_psnr_db()},
                              {"color_mesh_psnr_db", scores.color_mesh_psnr_db()},
                              {"by_material", materials_json},
                              {"by_best_view_quality", quality_json},
                              {"vertex_height_error_mean_m", dz_mean},
                              {"vertex_height_error_rms_m", dz_rms},
                              {"tdb_nodes", tdb.size()},
                              {"tdb_bytes", tdb_bytes},
                              {"observed_texels", observed},
                              {"raw_image_bytes", image_bytes},
                              {"tdb_to_image_ratio", ratio},
                              {"median_texture_ms", median(summary.times.texture_ms)},
                              {"wall_s", summary.wall_s},
                              {"real_time_factor", summary.real_time_factor()}};
    write_text_file(args.json_path, j.dump(2));
  }
  return 0;
}

}  // namespace terrascope::cli
