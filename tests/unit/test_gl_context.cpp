// The headless GL compute context (EGL surfaceless). Where Mesa is installed — CI included —
// a missing context is a failure, not a skip.

#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "gpu/headless_gl_context.hpp"
#include "gpu/texture_backend.hpp"

namespace terrascope::gpu {
namespace {

TEST(HeadlessGlContext, CreatesAGl43CoreContextWithCompute) {
  auto context = HeadlessGlContext::create(4, 3);
  const GlInfo info = context->info();
  EXPECT_TRUE(info.major > 4 || (info.major == 4 && info.minor >= 3)) << info.version;
  EXPECT_FALSE(info.renderer.empty());
  EXPECT_GE(info.max_compute_work_group_invocations, 1024);  // the GL 4.3 minimum
}

TEST(HeadlessGlContext, CanBeUsedFromAWorkerThread) {
  auto context = HeadlessGlContext::create(4, 3);
  GlInfo info;
  std::thread worker([&] {
    info = context->info();
    context->release_current();
  });
  worker.join();
  EXPECT_GE(info.major, 4);
}

}  // namespace
}  // namespace terrascope::gpu

namespace terrascope::gpu {
namespace {

TEST(TextureBackend, AutoPaintsOnTheGpuOnlyWhenTheRendererIsHardware) {
  EXPECT_TRUE(is_software_renderer("llvmpipe (LLVM 15.0.6, 256 bits)"));
  EXPECT_TRUE(is_software_renderer("softpipe"));
  EXPECT_FALSE(is_software_renderer("NVIDIA H100 PCIe/PCIe/SSE2"));
  EXPECT_FALSE(is_software_renderer("AMD Radeon RX 7900 XTX (radeonsi, navi31, LLVM 15.0.7, DRM 3.54)"));
  // On this machine: the painter `auto` makes follows the renderer the GL context reports, and
  // says once why when it is not the GL one.
  const std::string renderer = HeadlessGlContext::create(4, 3)->info().renderer;
  std::vector<std::string> said;
  const auto painter = texture_painter_factory(TextureBackend::kAuto, [&](const std::string& m) { said.push_back(m); })();
  EXPECT_STREQ(painter->name(), is_software_renderer(renderer) ? "cpu" : "gl") << renderer;
  EXPECT_EQ(said.size(), is_software_renderer(renderer) ? 1U : 0U);
  EXPECT_STREQ(texture_painter_factory(TextureBackend::kGl)()->name(), "gl");
  EXPECT_STREQ(texture_painter_factory(TextureBackend::kCpu)()->name(), "cpu");
  EXPECT_FALSE(parse_texture_backend("vulkan"));
}

}  // namespace
}  // namespace terrascope::gpu
