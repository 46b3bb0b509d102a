// Render speed of the terrain view (the paper's Figure 17: 18.85 fps with GPU textures, 7.12
// with CPU textures, 27.5 with the color mesh, on a GTX 275): 9 textured nodes (3 × 3, each
// 128 × 128 vertices and a 512 × 512 texture) plus 1 M voxels, drawn by TerrainScene into a
// 1280 × 800 VTK window (offscreen; under Xvfb with Mesa llvmpipe here).
//   texture_mesh      the TDB textures, nothing changes between frames;
//   color_mesh        the per-vertex color mesh;
//   texture_updates   every frame re-uploads the 9 textures, as a live batch that repainted
//                     them does (the CPU-texture pipeline's per-frame cost in the paper);
//   orbit             the texture mesh while the camera moves every frame;
//   texture_mesh_no_voxels  the 9 nodes alone (View > Voxels off);
//   texture_mesh_budget_*   with a point budget (every k-th voxel drawn).

#include <cmath>
#include <memory>
#include <random>

#include <benchmark/benchmark.h>

#include <vtkCamera.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/terrain/terrain_delta.hpp"
#include "ui/terrain_scene.hpp"

namespace terrascope {
namespace {

constexpr std::size_t kVoxels = 1'000'000;

float height(float x, float y) { return 0.6F * std::sin(0.11F * x) * std::cos(0.07F * y) + 0.02F * x; }

TerrainDelta make_scene_delta() {
  TerrainDelta delta;
  GroundMesh mdb;
  for (int cy = -128; cy < 256; ++cy) {
    for (int cx = -128; cx < 256; ++cx) {
      ColoredVoxel v;
      v.key = {cx, cy, static_cast<std::int32_t>(std::floor(height(static_cast<float>(cx) * 0.1F, static_cast<float>(cy) * 0.1F) / 0.1F))};
      v.x_m = (static_cast<float>(cx) + 0.5F) * 0.1F;
      v.y_m = (static_cast<float>(cy) + 0.5F) * 0.1F;
      v.z_m = height(v.x_m, v.y_m);
      v.cls = VoxelClass::kGround;
      v.r = 120, v.g = 110, v.b = 90, v.color_quality = 200;
      const GroundNode& node = mdb.add(v);
      (void)node;
      mdb.offer_color({cx, cy}, {static_cast<std::uint8_t>(100 + (cx & 63)), 110, static_cast<std::uint8_t>(80 + (cy & 63))}, 200);
    }
  }
  for (const auto& [key, node] : mdb.nodes()) {
    delta.meshes.push_back(mdb.build_mesh(key));
    auto texels = std::make_shared<std::vector<std::uint32_t>>(kTextureTexels);
    for (int ty = 0; ty < kTextureSide; ++ty) {
      for (int tx = 0; tx < kTextureSide; ++tx) {
        const auto shade = static_cast<std::uint8_t>(((tx / 16 + ty / 16) % 2) != 0 ? 90 : 160);
        (*texels)[static_cast<std::size_t>(ty * kTextureSide + tx)] = pack_texel(200, shade, static_cast<std::uint8_t>(shade - 10), 70);
      }
    }
    delta.textures.push_back({key, 1, texels});
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> xy(-12.8F, 25.6F), dz(0.2F, 6.0F);
  delta.nonground.reserve(kVoxels);
  for (std::size_t i = 0; i < kVoxels; ++i) {
    ColoredVoxel v;
    v.x_m = xy(rng);
    v.y_m = xy(rng);
    v.z_m = height(v.x_m, v.y_m) + dz(rng);
    v.cls = VoxelClass::kNonground;
    v.r = static_cast<std::uint8_t>(rng()), v.g = static_cast<std::uint8_t>(rng()), v.b = static_cast<std::uint8_t>(rng());
    v.color_quality = 100;
    delta.nonground.push_back(v);
  }
  return delta;
}

struct RenderFixture {
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  std::unique_ptr<ui::TerrainScene> scene;
  TerrainDelta delta = make_scene_delta();

  RenderFixture() {
    window->SetOffScreenRendering(1);
    window->SetMultiSamples(0);
    window->SetSize(1280, 800);
    window->AddRenderer(renderer);
    scene = std::make_unique<ui::TerrainScene>(renderer);
    scene->set_camera_mode(ui::CameraMode::kOrbit);
    scene->apply(delta);
    vtkCamera* camera = renderer->GetActiveCamera();
    camera->SetFocalPoint(6.4, 6.4, 0.0);
    camera->SetPosition(6.4, -38.0, 30.0);
    camera->SetViewUp(0.0, 0.0, 1.0);
    renderer->ResetCameraClippingRange();
    window->Render();  // first frame: shader compilation and the uploads
    window->WaitForCompletion();
  }
};

RenderFixture& fixture() {
  static RenderFixture f;
  return f;
}

void render(benchmark::State& state, ui::GroundColoring coloring, bool update_textures, bool orbit, bool voxels = true,
            std::size_t budget = 0) {
  RenderFixture& f = fixture();
  f.scene->set_coloring(coloring);
  f.scene->set_voxels_visible(voxels);
  f.scene->set_point_budget(budget);
  f.window->Render();
  f.window->WaitForCompletion();
  std::size_t frame = 0;
  for (auto _ : state) {
    if (update_textures) {
      TerrainDelta textures_only;
      textures_only.textures = f.delta.textures;
      f.scene->apply(textures_only);
    }
    if (orbit) {
      f.renderer->GetActiveCamera()->Azimuth(2.0);
      f.renderer->ResetCameraClippingRange();
    }
    f.window->Render();
    f.window->WaitForCompletion();
    ++frame;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(frame), benchmark::Counter::kIsRate);
  state.counters["voxels"] = static_cast<double>(f.scene->counts().voxels);
  state.counters["drawn"] = voxels ? static_cast<double>(f.scene->counts().voxels_drawn) : 0.0;
  state.counters["nodes"] = static_cast<double>(f.scene->counts().nodes);
}

BENCHMARK_CAPTURE(render, texture_mesh, ui::GroundColoring::kTexture, false, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, color_mesh, ui::GroundColoring::kColorMesh, false, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, texture_updates, ui::GroundColoring::kTexture, true, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, texture_mesh_no_voxels, ui::GroundColoring::kTexture, false, false, false)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, texture_mesh_budget_250k, ui::GroundColoring::kTexture, false, false, true, 250'000)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, texture_mesh_budget_500k, ui::GroundColoring::kTexture, false, false, true, 500'000)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, orbit, ui::GroundColoring::kTexture, false, true)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace terrascope
