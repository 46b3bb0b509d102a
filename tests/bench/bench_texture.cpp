// Node-texture painting per job (docs/architecture.md §5): the CPU reference on all hardware threads
// against the GLSL compute painter (on Mesa's llvmpipe where there is no GPU). The job is
// realistic for a car: a flat-ish node 5–18 m in front of a camera 1.7 m up, with one 659 × 493
// image, or three (the same camera 1.5 m apart along the drive). Each iteration paints a fresh
// (unmapped) texture; the GL painter keeps the batch's images uploaded across jobs unless the
// case says new_images. Counters: painted texels per second, and texels considered (the whole
// 512 × 512 texture, every texel is tested) per second.

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/base/allocator_tuning.hpp"
#include "core/terrain/texture_painter_cpu.hpp"
#include "gpu/gl_texture_painter.hpp"
#include "tests/support/texture_scene.hpp"

namespace terrascope::bench {
namespace {

TextureJob road_job(int views) {
  const PinholeIntrinsics k;
  auto images = std::make_shared<TextureImages>();
  for (int i = 0; i < views; ++i)
    images->bgr.push_back(textured_image(k.width, k.height, static_cast<std::uint32_t>(i + 1)));
  images->id = 1;
  TextureJob job = flat_job(images);
  for (int iy = -1; iy <= kNodeCells; ++iy) {
    for (int ix = -1; ix <= kNodeCells; ++ix) {
      const float x = (static_cast<float>(ix) + 0.5F) * job.cell_size_m;
      const float y = (static_cast<float>(iy) + 0.5F) * job.cell_size_m;
      job.heights[static_cast<std::size_t>(job_vertex(ix, iy))] = 0.05F * std::sin(0.9F * x) * std::cos(0.7F * y);
    }
  }
  std::fill(job.visibility.begin(), job.visibility.end(), (1U << views) - 1U);
  // The node starts 5 m ahead of the first camera; the later ones have driven on by 1.5 m each.
  for (int i = 0; i < views; ++i) {
    job.views.push_back(looking_view(i, k, {-5.0 + 1.5 * i, 6.4, 1.7}, 0.0, 0.17));
  }
  return job;
}

void paint_jobs(benchmark::State& state, TexturePainter& painter, int views, bool new_images) {
  TextureJob job = road_job(views);
  std::vector<std::uint32_t> texels(kTextureTexels, 0U);
  std::uint64_t next_id = 2;
  double painted = 0.0, seconds = 0.0;
  for (auto _ : state) {
    std::fill(texels.begin(), texels.end(), 0U);  // outside the timed part
    if (new_images) {
      auto images = std::make_shared<TextureImages>(*job.images);
      images->id = next_id++;
      job.images = std::move(images);
    }
    const auto start = std::chrono::steady_clock::now();
    const std::size_t changed = painter.paint(job, texels);
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    benchmark::DoNotOptimize(texels.data());
    state.SetIterationTime(elapsed.count());
    painted += static_cast<double>(changed);
    seconds += elapsed.count();
  }
  const double jobs = static_cast<double>(state.iterations());
  state.counters["painted_per_job"] = painted / jobs;
  state.counters["painted_texels_per_s"] = painted / seconds;
  state.counters["considered_texels_per_s"] = jobs * kTextureTexels / seconds;
}

CpuTexturePainter& cpu_painter() {
  static CpuTexturePainter painter;  // one thread per hardware thread
  return painter;
}

// Created on first use on the benchmark thread, which then owns its context.
gpu::GlTexturePainter* gl_painter(std::string& error) {
  static std::string failure;
  static const std::unique_ptr<gpu::GlTexturePainter> painter = []() -> std::unique_ptr<gpu::GlTexturePainter> {
    try {
      return gpu::GlTexturePainter::create();
    } catch (const gpu::GpuError& e) {
      failure = e.what();
      return nullptr;
    }
  }();
  error = failure;
  return painter.get();
}

void BM_Cpu(benchmark::State& state, int views) {
  state.SetLabel(std::to_string(cpu_painter().threads()) + " threads");
  paint_jobs(state, cpu_painter(), views, false);
}

void BM_Gl(benchmark::State& state, int views, bool new_images) {
  std::string error;
  gpu::GlTexturePainter* painter = gl_painter(error);
  if (painter == nullptr) {
    state.SkipWithError(("no GL 4.3 context: " + error).c_str());
    return;
  }
  state.SetLabel(painter->info().renderer);
  paint_jobs(state, *painter, views, new_images);
}

BENCHMARK_CAPTURE(BM_Cpu, 1view, 1)->Name("texture/cpu/1view")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_Cpu, 3views, 3)->Name("texture/cpu/3views")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_Gl, 1view, 1, false)->Name("texture/gl/1view")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_Gl, 3views, 3, false)->Name("texture/gl/3views")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK_CAPTURE(BM_Gl, 3views_new_images, 3, true)
    ->Name("texture/gl/3views_new_images")
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

}  // namespace
}  // namespace terrascope::bench
