#pragma once
// A headless OpenGL ≥ 4.3 core context for compute work, created with EGL on Mesa's
// surfaceless platform (no X server needed). It is made current on the thread that calls
// make_current() and never shared with the UI's context (docs/architecture.md §5).

#include <memory>
#include <string>

#include "core/base/error.hpp"

namespace terrascope::gpu {

class GpuError : public Error {
 public:
  using Error::Error;
};

struct GlInfo {
  std::string vendor;
  std::string renderer;
  std::string version;
  int major = 0;
  int minor = 0;
  int max_compute_work_group_invocations = 0;
};

class HeadlessGlContext {
 public:
  // Throws GpuError saying which step failed when no such context can be created.
  static std::unique_ptr<HeadlessGlContext> create(int major = 4, int minor = 3);
  ~HeadlessGlContext();
  HeadlessGlContext(const HeadlessGlContext&) = delete;
  HeadlessGlContext& operator=(const HeadlessGlContext&) = delete;

  void make_current();
  void release_current();
  bool is_current() const;  // current on the calling thread
  GlInfo info();  // makes the context current on the calling thread

 private:
  struct Impl;
  explicit HeadlessGlContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace terrascope::gpu
