// The GLSL compute painter against the CPU reference on one bumpy, partly hidden node, and on
// its own against a camera whose projection is worked out by hand. Where Mesa is installed —
// CI included — a missing GL context is a failure, not a skip.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "core/terrain/texture_painter_cpu.hpp"
#include "gpu/gl_texture_painter.hpp"
#include "tests/support/texture_scene.hpp"

namespace terrascope::gpu {
namespace {

std::size_t index(int tx, int ty) { return static_cast<std::size_t>(ty) * kTextureSide + static_cast<std::size_t>(tx); }

// A node of smooth hills with a 20 cm kerb, holes (a block, scattered ones, the west border),
// two stray vertices 2 m up, seen by three cameras 1.7 m high from the west, the south and the
// north-east, each with some vertices it does not see and a range that cuts the node; a band of
// texels already painted with random colors and qualities.
struct EquivalenceScene {
  std::shared_ptr<TextureImages> images = std::make_shared<TextureImages>();
  TextureJob job;
  std::vector<std::uint32_t> texels = std::vector<std::uint32_t>(kTextureTexels, 0U);

  EquivalenceScene() {
    const PinholeIntrinsics k;
    for (std::uint32_t seed = 1; seed <= 3; ++seed) images->bgr.push_back(textured_image(k.width, k.height, seed));
    images->camera_index = {0, 1, 2};
    images->id = 7;
    job = flat_job(images);
    job.range_m = 15.0F;  // shorter than the default, so that the range cuts every view's part of the node
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> unit(0.0F, 1.0F);
    for (int iy = -1; iy <= kNodeCells; ++iy) {
      for (int ix = -1; ix <= kNodeCells; ++ix) {
        const float x = (static_cast<float>(ix) + 0.5F) * job.cell_size_m;
        const float y = (static_cast<float>(iy) + 0.5F) * job.cell_size_m;
        float z = 0.4F * std::sin(0.7F * x) * std::cos(0.5F * y) + 0.08F * std::sin(2.3F * x + 1.1F * y);
        if (x > 7.0F) z += 0.2F;  // the kerb, within one cell: steep but under max_rise_m
        const bool hole = ix == -1 || (ix >= 30 && ix < 36 && iy >= 90 && iy < 96) || unit(rng) < 0.02F;
        job.heights[static_cast<std::size_t>(job_vertex(ix, iy))] = hole ? kNoHeight : z;
      }
    }
    job.heights[static_cast<std::size_t>(job_vertex(50, 50))] += 2.0F;
    job.heights[static_cast<std::size_t>(job_vertex(100, 20))] += 2.0F;

    // Image order differs from view order, to catch an index mix-up.
    job.views.push_back(looking_view(2, k, {-4.0, 5.0, 1.7}, 0.0, 0.26));
    job.views.push_back(looking_view(0, k, {6.4, -4.0, 1.7}, std::numbers::pi / 2.0, 0.26));
    job.views.push_back(looking_view(1, k, {15.0, 14.0, 1.8}, std::atan2(6.4 - 14.0, 6.4 - 15.0), 0.21));
    for (int iy = -1; iy <= kNodeCells; ++iy) {
      for (int ix = -1; ix <= kNodeCells; ++ix) {
        std::uint32_t mask = 0b111U;
        if ((ix - 40) * (ix - 40) + (iy - 60) * (iy - 60) < 12 * 12) mask &= ~0b001U;
        if (iy > 100 && ix < 40) mask &= ~0b010U;
        if ((ix * 7 + iy * 3) % 11 == 0) mask &= ~0b100U;
        if (ix >= 100 && ix < 110 && iy >= 100 && iy < 110) mask = 0U;
        job.visibility[static_cast<std::size_t>(job_vertex(ix, iy))] = mask;
      }
    }
    std::uniform_int_distribution<std::uint32_t> any(0U, 0xFFFFFFFFU);
    for (int ty = 256; ty < 384; ++ty) {
      for (int tx = 0; tx < kTextureSide; ++tx) texels[index(tx, ty)] = any(rng);
    }
  }
};

int channel_difference(std::uint32_t a, std::uint32_t b) {
  int worst = 0;
  for (int shift = 0; shift < 32; shift += 8) {
    const auto ca = static_cast<int>((a >> shift) & 0xFFU), cb = static_cast<int>((b >> shift) & 0xFFU);
    worst = std::max(worst, std::abs(ca - cb));
  }
  return worst;
}

TEST(GlTexturePainter, MatchesTheCpuPainterOnABumpyPartlyHiddenNode) {
  const auto gl = GlTexturePainter::create();  // throws, and fails the test, without GL 4.3
  const GlInfo info = gl->info();
  ASSERT_TRUE(info.major > 4 || (info.major == 4 && info.minor >= 3)) << info.version;
  std::printf("GL: %s, %s\n", info.renderer.c_str(), info.version.c_str());

  const EquivalenceScene scene;
  std::vector<std::uint32_t> cpu_texels = scene.texels, gl_texels = scene.texels;
  CpuTexturePainter cpu;
  const std::size_t cpu_changed = cpu.paint(scene.job, cpu_texels);
  const std::size_t gl_changed = gl->paint(scene.job, gl_texels);

  // Tolerance: 2/255 per channel, X included; float division, sqrt and the order of a few
  // operations may differ between the compilers, which can flip a rounding or a boundary test.
  constexpr int kTolerance = 2;
  std::size_t painted = 0, within = 0, identical = 0, quality_mismatches = 0;
  int max_difference = 0;
  for (std::size_t i = 0; i < scene.texels.size(); ++i) {
    if (cpu_texels[i] == scene.texels[i] && gl_texels[i] == scene.texels[i]) continue;
    ++painted;
    const int diff = channel_difference(cpu_texels[i], gl_texels[i]);
    max_difference = std::max(max_difference, diff);
    if (diff <= kTolerance) ++within;
    if (diff == 0) ++identical;
    if (texel_quality(cpu_texels[i]) != texel_quality(gl_texels[i])) ++quality_mismatches;
  }
  const double within_fraction = static_cast<double>(within) / static_cast<double>(std::max<std::size_t>(painted, 1));
  std::printf(
      "painted by either: %zu (cpu %zu, gl %zu); identical %zu; within %d/255: %.4f %%; max difference %d; "
      "X-byte mismatches %zu\n",
      painted, cpu_changed, gl_changed, identical, kTolerance, 100.0 * within_fraction, max_difference,
      quality_mismatches);
  RecordProperty("painted", static_cast<int>(painted));
  RecordProperty("max_difference", max_difference);
  RecordProperty("quality_mismatches", static_cast<int>(quality_mismatches));

  EXPECT_GE(cpu_changed, 50000U);  // the job is not trivially empty
  EXPECT_NEAR(static_cast<double>(gl_changed), static_cast<double>(cpu_changed),
              0.005 * static_cast<double>(cpu_changed));
  EXPECT_GE(within_fraction, 0.995);

  // The band painted before competes: of its texels that the views see (they paint an empty
  // texture there), some keep their better observation and some are replaced.
  std::vector<std::uint32_t> fresh(kTextureTexels, 0U);
  cpu.paint(scene.job, fresh);
  std::size_t kept = 0, replaced = 0;
  for (int ty = 256; ty < 384; ++ty) {
    for (int tx = 0; tx < kTextureSide; ++tx) {
      if (fresh[index(tx, ty)] == 0U) continue;
      const bool same = cpu_texels[index(tx, ty)] == scene.texels[index(tx, ty)];
      (same ? kept : replaced) += 1;
    }
  }
  std::printf("pre-painted band, seen texels: %zu kept, %zu replaced\n", kept, replaced);
  EXPECT_GT(kept, 5000U);
  EXPECT_GT(replaced, 5000U);
}

// Flat ground at z = 0 seen from 10 m straight above: u = 40·x + 73.5 and v = 502.5 − 40·y px,
// which puts texel (tx, ty)'s centre at pixel (tx + 74, 502 − ty), on pixel centres.
struct TopDownScene {
  static constexpr int kWidth = 659, kHeight = 493;
  static constexpr float kHeightM = 10.0F;
  std::shared_ptr<TextureImages> images = std::make_shared<TextureImages>();
  TextureJob job;

  TopDownScene() {
    // The pixel's coordinates in its color: R = u mod 256, G = v mod 256, B the 256-blocks.
    cv::Mat img(kHeight, kWidth, CV_8UC3);
    for (int v = 0; v < kHeight; ++v) {
      for (int u = 0; u < kWidth; ++u) {
        img.at<cv::Vec3b>(v, u) = {static_cast<std::uint8_t>(u / 256 + 4 * (v / 256)),
                                   static_cast<std::uint8_t>(v % 256), static_cast<std::uint8_t>(u % 256)};
      }
    }
    images->bgr = {img};
    images->id = 1;
    job = flat_job(images);
    // fx = fy = 400, principal (329.5, 246.5), camera at (6.4, 6.4, 10) looking down with its
    // x axis east and y axis south: P = K·[R | −R·C], R = diag(1, −1, −1).
    TextureView view;
    view.image = 0;
    view.P = {400.0F, 0.0F,    -329.5F, -400.0F * 6.4F + 329.5F * kHeightM,  //
              0.0F,   -400.0F, -246.5F, 400.0F * 6.4F + 246.5F * kHeightM,   //
              0.0F,   0.0F,    -1.0F,   kHeightM};
    view.center_m = {6.4F, 6.4F, kHeightM};
    view.principal_px = {329.5F, 246.5F};
    view.corner_radius_px = std::hypot(329.5F, 246.5F);  // to corner (0, 0), the farthest
    job.views = {view};
    std::fill(job.visibility.begin(), job.visibility.end(), 1U);
    for (int iy = 40; iy < 50; ++iy) {
      for (int ix = 20; ix < 30; ++ix) job.visibility[static_cast<std::size_t>(job_vertex(ix, iy))] = 0U;
    }
    for (int iy = 60; iy < 64; ++iy) {
      for (int ix = 60; ix < 64; ++ix) job.heights[static_cast<std::size_t>(job_vertex(ix, iy))] = kNoHeight;
    }
    job.heights[static_cast<std::size_t>(job_vertex(90, 30))] = 2.0F;  // a stray vertex: its triangles rise too much
  }
};

// The grid quad under a texel: vertices ix, ix + 1 by iy, iy + 1 (texture_job.hpp).
struct Quad {
  int ix, iy;
  Quad(int tx, int ty) : ix((tx + 2) / 4 - 1), iy((ty + 2) / 4 - 1) {}  // ⌊(t + ½)/4 − ½⌋ for t ≥ 0
  // Whether all (any) of its four vertices lie in the block [x0, x1) × [y0, y1).
  bool all_in(int x0, int x1, int y0, int y1) const { return ix >= x0 && ix + 1 < x1 && iy >= y0 && iy + 1 < y1; }
  bool any_in(int x0, int x1, int y0, int y1) const { return ix + 1 >= x0 && ix < x1 && iy + 1 >= y0 && iy < y1; }
};

int modular_difference(int a, int b) {
  const int d = std::abs(a - b) % 256;
  return std::min(d, 256 - d);
}

TEST(GlTexturePainter, PaintsWhatAHandProjectionPredicts) {
  const auto gl = GlTexturePainter::create();
  const TopDownScene scene;
  std::vector<std::uint32_t> texels(kTextureTexels, 0U);
  const auto kept = pack_texel(255, 1, 2, 3);
  for (int ty = 300; ty < 340; ++ty) {
    for (int tx = 300; tx < 340; ++tx) texels[index(tx, ty)] = kept;
  }
  for (int ty = 100; ty < 120; ++ty) {
    for (int tx = 400; tx < 420; ++tx) texels[index(tx, ty)] = pack_texel(1, 9, 9, 9);
  }
  const std::vector<std::uint32_t> before = texels;
  const std::size_t changed = gl->paint(scene.job, texels);

  std::size_t differing = 0;
  for (std::size_t i = 0; i < texels.size(); ++i) differing += texels[i] != before[i] ? 1U : 0U;
  EXPECT_EQ(changed, differing);

  const float s = scene.job.cell_size_m / 4.0F;
  int bad_color = 0, bad_quality = 0, painted_checked = 0;
  for (int ty = 0; ty < kTextureSide; ++ty) {
    for (int tx = 0; tx < kTextureSide; ++tx) {
      const std::uint32_t t = texels[index(tx, ty)];
      const Quad quad(tx, ty);
      const int u = tx + 74, v = 502 - ty;
      const bool unpainted =
          v > TopDownScene::kHeight - 1 || v < 0 || quad.all_in(20, 30, 40, 50) || quad.all_in(60, 64, 60, 64);
      if (unpainted) {
        // v = 0 and v = h − 1 lie exactly on the image's edge: either way is right.
        if (v != TopDownScene::kHeight - 1 && v != 0) {
          EXPECT_EQ(t, before[index(tx, ty)]) << tx << ", " << ty;
        }
        continue;
      }
      if (tx >= 361 && tx <= 362 && ty >= 121 && ty <= 122) {
        EXPECT_EQ(t, before[index(tx, ty)]) << "next to the stray vertex: " << tx << ", " << ty;
        continue;  // whichever the split, these texels' triangles have the stray vertex as a corner
      }
      const bool depends_on_split =
          quad.any_in(20, 30, 40, 50) || quad.any_in(60, 64, 60, 64) || quad.any_in(90, 91, 30, 31);
      if (depends_on_split) continue;
      const bool preserved = tx >= 300 && tx < 340 && ty >= 300 && ty < 340;
      if (preserved) {
        EXPECT_EQ(t, kept);
        continue;
      }
      ++painted_checked;
      // The quality from the hand geometry: normal up, the camera 10 m above.
      const float x = (static_cast<float>(tx) + 0.5F) * s, y = (static_cast<float>(ty) + 0.5F) * s;
      const float d = std::sqrt((6.4F - x) * (6.4F - x) + (6.4F - y) * (6.4F - y) +
                                TopDownScene::kHeightM * TopDownScene::kHeightM);
      const float r = std::hypot(static_cast<float>(u) - 329.5F, static_cast<float>(v) - 246.5F) /
                      scene.job.views[0].corner_radius_px;
      const int q = texel_view_quality(d, r, TopDownScene::kHeightM / d);
      bad_quality += std::abs(q - texel_quality(t)) > 1;
      const bool blended = tx >= 400 && tx < 420 && ty >= 100 && ty < 120;  // held (9, 9, 9) at quality 1
      if (blended) {
        // Weighted by quality: (9·1 + c·q + ⌊(1 + q)/2⌋) / (1 + q), within 1 of it.
        auto blend = [q](int c) { return (9 + c * q + (1 + q) / 2) / (1 + q); };
        bad_color += std::abs(texel_r(t) - blend(u % 256)) > 1 || std::abs(texel_g(t) - blend(v % 256)) > 1 ||
                     std::abs(texel_b(t) - blend(u / 256 + 4 * (v / 256))) > 1;
        continue;
      }
      bad_color += modular_difference(texel_r(t), u % 256) > 1 || modular_difference(texel_g(t), v % 256) > 1 ||
                   texel_b(t) != u / 256 + 4 * (v / 256);
    }
  }
  EXPECT_GT(painted_checked, 200000);
  EXPECT_EQ(bad_color, 0);
  EXPECT_EQ(bad_quality, 0);

  // A new image set (another id) replaces the uploaded one: the colors follow it.
  auto inverted = std::make_shared<TextureImages>();
  inverted->bgr = {cv::Scalar::all(255) - scene.images->bgr[0]};
  inverted->id = 2;
  TextureJob job = scene.job;
  job.images = inverted;
  std::vector<std::uint32_t> again(kTextureTexels, 0U);
  ASSERT_GT(gl->paint(job, again), 0U);
  const std::uint32_t t = again[index(100, 300)];  // pixel (174, 202)
  EXPECT_EQ(texel_r(t), 255 - 174);
  EXPECT_EQ(texel_g(t), 255 - 202);
}

TEST(GlTexturePainter, RefusesMalformedJobsLikeTheCpuPainter) {
  const auto gl = GlTexturePainter::create();
  CpuTexturePainter cpu(1);
  const TopDownScene scene;
  std::vector<std::uint32_t> texels(kTextureTexels, 0U);
  auto expect_refused = [&](const TextureJob& job, const char* what) {
    EXPECT_EQ(gl->paint(job, texels), 0U) << what;
    EXPECT_EQ(cpu.paint(job, texels), 0U) << what;
    EXPECT_TRUE(std::all_of(texels.begin(), texels.end(), [](std::uint32_t t) { return t == 0U; })) << what;
  };
  TextureJob job = scene.job;
  job.heights.resize(100);
  expect_refused(job, "heights of the wrong size");
  job = scene.job;
  job.visibility.pop_back();
  expect_refused(job, "visibility of the wrong size");
  job = scene.job;
  job.views[0].image = 1;
  expect_refused(job, "image index past the end");
  job.views[0].image = -1;
  expect_refused(job, "negative image index");
  job = scene.job;
  job.views.assign(kMaxJobViews + 1, scene.job.views[0]);
  expect_refused(job, "too many views");
  job = scene.job;
  job.images = nullptr;
  expect_refused(job, "no images");
  job = scene.job;
  auto gray = std::make_shared<TextureImages>();
  gray->bgr = {cv::Mat(TopDownScene::kHeight, TopDownScene::kWidth, CV_8UC1, cv::Scalar(0))};
  gray->id = 3;
  job.images = gray;
  expect_refused(job, "an image that is not 8-bit BGR");
  std::vector<std::uint32_t> small(100, 0U);
  EXPECT_EQ(gl->paint(scene.job, small), 0U);

  // The painter is still usable.
  EXPECT_GT(gl->paint(scene.job, texels), 200000U);
}

TEST(GlTexturePainter, WorksOnTheThreadThatCreatesIt) {
  std::size_t changed = 0;
  std::thread worker([&] {
    const auto gl = GlTexturePainter::create();
    const TopDownScene scene;
    std::vector<std::uint32_t> texels(kTextureTexels, 0U);
    changed = gl->paint(scene.job, texels);
  });
  worker.join();
  EXPECT_GT(changed, 200000U);
}

}  // namespace
}  // namespace terrascope::gpu
