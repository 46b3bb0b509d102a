// epoxy must come before any other GL header.
#include <epoxy/gl.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "gpu/gl_texture_painter.hpp"
#include "gpu/shader_sources.hpp"

namespace terrascope::gpu {
namespace {

constexpr int kLocalSize = 16;  // paint_node_texture.comp's local_size_x and _y
static_assert(kTextureSide % kLocalSize == 0);

// The buffers; for the SSBOs the value is the shader's binding (0–4), the counter is at atomic binding 0.
enum Buffer : std::size_t { kHeights, kVisibility, kViews, kImages, kTexels, kChanged, kBufferCount };
// The shader's explicit uniform locations.
enum Uniform : GLint { kCellSize = 0, kRange = 1, kMaxRise = 2, kViewCount = 3 };

// paint_node_texture.comp's View in std430 layout: vec4 rows, so no padding rules to get wrong.
struct GpuView {
  std::array<float, 12> P;
  std::array<float, 4> center_radius;
  std::array<float, 4> principal;
  std::array<std::uint32_t, 4> image;  // byte offset, row stride, width, height
};
static_assert(sizeof(GpuView) == 96);

// Where an uploaded image lies in the image buffer; width 0 for an image no view may use.
struct ImageSlot {
  std::uint32_t offset = 0;
  std::uint32_t stride = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

std::string hex(GLenum e) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04x", static_cast<unsigned>(e));
  return buf;
}

void check_gl(const char* what) {
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    throw GpuError(std::string("GL: ") + what + " failed (" + hex(e) + ")");
}

std::string shader_log(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetShaderInfoLog(shader, length, nullptr, log.data());
  return log.c_str();  // without the terminating NUL
}

std::string program_log(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetProgramInfoLog(program, length, nullptr, log.data());
  return log.c_str();
}

GLuint build_program(std::string_view source) {
  const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
  const char* text = source.data();
  const auto length = static_cast<GLint>(source.size());
  glShaderSource(shader, 1, &text, &length);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = shader_log(shader);
    glDeleteShader(shader);
    throw GpuError("GL: paint_node_texture.comp does not compile:\n" + log);
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, shader);
  glLinkProgram(program);
  glDeleteShader(shader);  // freed with the program
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = program_log(program);
    glDeleteProgram(program);
    throw GpuError("GL: paint_node_texture.comp does not link:\n" + log);
  }
  return program;
}

void allocate(GLenum target, GLuint buffer, GLsizeiptr bytes) {
  glBindBuffer(target, buffer);
  glBufferData(target, bytes, nullptr, GL_DYNAMIC_DRAW);
}

void upload(GLenum target, GLuint buffer, GLintptr offset, GLsizeiptr bytes, const void* data) {
  glBindBuffer(target, buffer);
  glBufferSubData(target, offset, bytes, data);
}

}  // namespace

struct GlTexturePainter::Impl {
  std::unique_ptr<HeadlessGlContext> context;
  GlInfo info;
  GLuint program = 0;
  std::array<GLuint, kBufferCount> buffers{};
  GLint64 max_block_bytes = 0;  // GL_MAX_SHADER_STORAGE_BLOCK_SIZE: caps the image buffer
  GLsizeiptr image_capacity = 0;
  std::uint64_t images_id = 0;  // the set in the image buffer; 0: none (or not cacheable)
  std::vector<ImageSlot> slots;
  std::vector<GpuView> views;  // staging, reused

  ~Impl() {
    if (!context) return;
    try {
      if (!context->is_current()) context->make_current();
    } catch (const GpuError&) {
      return;  // current on another thread: destroying the context frees its objects
    }
    glDeleteBuffers(static_cast<GLsizei>(buffers.size()), buffers.data());
    if (program != 0) glDeleteProgram(program);
  }

  // The set is in the buffer already, image by image the same shape.
  bool images_cached(const TextureImages& images) const {
    if (images.id == 0 || images.id != images_id || images.bgr.size() != slots.size()) return false;
    for (std::size_t i = 0; i < slots.size(); ++i) {
      const cv::Mat& m = images.bgr[i];
      const bool ok = paintable_image(m) ? slots[i].width == static_cast<std::uint32_t>(m.cols) &&
                                         slots[i].height == static_cast<std::uint32_t>(m.rows)
                                   : slots[i].width == 0;
      if (!ok) return false;
    }
    return true;
  }

  void upload_images(const TextureImages& images) {
    images_id = 0;  // until the upload is complete
    slots.assign(images.bgr.size(), ImageSlot{});
    std::uint64_t bytes = 0;
    for (std::size_t i = 0; i < images.bgr.size(); ++i) {
      const cv::Mat& m = images.bgr[i];
      if (!paintable_image(m)) continue;  // no valid job's view refers to it
      const auto stride = static_cast<std::uint64_t>(m.cols) * 3U;
      slots[i] = {static_cast<std::uint32_t>(bytes), static_cast<std::uint32_t>(stride),
                  static_cast<std::uint32_t>(m.cols), static_cast<std::uint32_t>(m.rows)};
      bytes += stride * static_cast<std::uint64_t>(m.rows);
      bytes = (bytes + 3U) & ~std::uint64_t{3};  // each image starts on a word
      if (bytes > static_cast<std::uint64_t>(max_block_bytes) || bytes > std::numeric_limits<std::uint32_t>::max()) {
        throw GpuError("GL: the " + std::to_string(images.bgr.size()) + " images of set " + std::to_string(images.id) +
                       " exceed the shader storage block limit of " + std::to_string(max_block_bytes) + " bytes");
      }
    }
    const auto needed = static_cast<GLsizeiptr>(std::max<std::uint64_t>(bytes, 4U));
    if (needed > image_capacity) {
      // Grow only, with headroom, so a batch with one more camera image does not reallocate again.
      image_capacity = std::min<GLsizeiptr>(std::max(needed, image_capacity + image_capacity / 2),
                                            static_cast<GLsizeiptr>(max_block_bytes));
      allocate(GL_SHADER_STORAGE_BUFFER, buffers[kImages], image_capacity);
    }
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffers[kImages]);
    for (std::size_t i = 0; i < images.bgr.size(); ++i) {
      const cv::Mat& m = images.bgr[i];
      if (slots[i].width == 0) continue;
      const auto row_bytes = static_cast<GLsizeiptr>(slots[i].stride);
      if (m.isContinuous()) {
        glBufferSubData(GL_SHADER_STORAGE_BUFFER, slots[i].offset, row_bytes * m.rows, m.data);
      } else {
        for (int y = 0; y < m.rows; ++y) {
          glBufferSubData(GL_SHADER_STORAGE_BUFFER, slots[i].offset + row_bytes * y, row_bytes, m.ptr(y));
        }
      }
    }
    check_gl("uploading the images");
    images_id = images.id;
  }
};

GlTexturePainter::GlTexturePainter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GlTexturePainter::~GlTexturePainter() = default;

std::unique_ptr<GlTexturePainter> GlTexturePainter::create() {
  auto impl = std::make_unique<Impl>();
  impl->context = HeadlessGlContext::create(4, 3);
  impl->info = impl->context->info();  // and makes it current on this thread
  if (impl->info.major < 4 || (impl->info.major == 4 && impl->info.minor < 3)) {
    throw GpuError("GL: " + impl->info.version + " has no compute shaders (4.3 needed)");
  }
  impl->program = build_program(shaders::kPaintNodeTexture);
  glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &impl->max_block_bytes);
  glGenBuffers(static_cast<GLsizei>(impl->buffers.size()), impl->buffers.data());
  const auto& b = impl->buffers;
  allocate(GL_SHADER_STORAGE_BUFFER, b[kHeights], kJobGridVertices * GLsizeiptr{sizeof(float)});
  allocate(GL_SHADER_STORAGE_BUFFER, b[kVisibility], kJobGridVertices * GLsizeiptr{sizeof(std::uint32_t)});
  allocate(GL_SHADER_STORAGE_BUFFER, b[kViews], kMaxJobViews * GLsizeiptr{sizeof(GpuView)});
  allocate(GL_SHADER_STORAGE_BUFFER, b[kTexels], static_cast<GLsizeiptr>(kTextureBytes));
  allocate(GL_ATOMIC_COUNTER_BUFFER, b[kChanged], GLsizeiptr{sizeof(GLuint)});
  impl->image_capacity = 4;  // a job without views has no images, but the binding needs a store
  allocate(GL_SHADER_STORAGE_BUFFER, b[kImages], impl->image_capacity);
  check_gl("creating the buffers");
  return std::unique_ptr<GlTexturePainter>(new GlTexturePainter(std::move(impl)));
}

GlInfo GlTexturePainter::info() const { return impl_->info; }

std::size_t GlTexturePainter::paint(const TextureJob& job, std::span<std::uint32_t> texels) {
  if (!valid_texture_job(job, texels)) return 0;
  Impl& g = *impl_;
  if (!g.context->is_current()) g.context->make_current();  // throws if it is current elsewhere
  if (!g.images_cached(*job.images)) g.upload_images(*job.images);

  g.views.resize(job.views.size());
  for (std::size_t k = 0; k < job.views.size(); ++k) {
    const TextureView& v = job.views[k];
    const ImageSlot& slot = g.slots[static_cast<std::size_t>(v.image)];
    g.views[k] = {v.P,
                  {v.center_m[0], v.center_m[1], v.center_m[2], v.corner_radius_px},
                  {v.principal_px[0], v.principal_px[1], 0.0F, 0.0F},
                  {slot.offset, slot.stride, slot.width, slot.height}};
  }
  const auto& b = g.buffers;
  upload(GL_SHADER_STORAGE_BUFFER, b[kHeights], 0, kJobGridVertices * GLsizeiptr{sizeof(float)}, job.heights.data());
  upload(GL_SHADER_STORAGE_BUFFER, b[kVisibility], 0, kJobGridVertices * GLsizeiptr{sizeof(std::uint32_t)},
         job.visibility.data());
  if (!g.views.empty()) {
    upload(GL_SHADER_STORAGE_BUFFER, b[kViews], 0, static_cast<GLsizeiptr>(g.views.size() * sizeof(GpuView)),
           g.views.data());
  }
  upload(GL_SHADER_STORAGE_BUFFER, b[kTexels], 0, static_cast<GLsizeiptr>(kTextureBytes), texels.data());
  const GLuint zero = 0;
  upload(GL_ATOMIC_COUNTER_BUFFER, b[kChanged], 0, GLsizeiptr{sizeof zero}, &zero);

  glUseProgram(g.program);
  glUniform1f(kCellSize, job.cell_size_m);
  glUniform1f(kRange, job.range_m);
  glUniform1f(kMaxRise, job.max_rise_m);
  glUniform1i(kViewCount, static_cast<GLint>(job.views.size()));
  for (const Buffer buffer : {kHeights, kVisibility, kViews, kImages, kTexels}) {
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, static_cast<GLuint>(buffer), b[buffer]);
  }
  glBindBufferBase(GL_ATOMIC_COUNTER_BUFFER, 0, b[kChanged]);
  constexpr auto kGroups = static_cast<GLuint>(kTextureSide / kLocalSize);
  glDispatchCompute(kGroups, kGroups, 1);
  // The read-backs below are buffer updates in GL's terms: they must see the shader's writes.
  glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);

  glBindBuffer(GL_SHADER_STORAGE_BUFFER, b[kTexels]);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(kTextureBytes), texels.data());
  GLuint changed = 0;
  glBindBuffer(GL_ATOMIC_COUNTER_BUFFER, b[kChanged]);
  glGetBufferSubData(GL_ATOMIC_COUNTER_BUFFER, 0, GLsizeiptr{sizeof changed}, &changed);
  check_gl("painting a node texture");
  return changed;
}

}  // namespace terrascope::gpu
