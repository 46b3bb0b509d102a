#include "core/export/ply_writer.hpp"

#include <array>
#include <bit>
#include <string>

#include "core/base/error.hpp"

namespace terrascope {
namespace {

constexpr std::size_t kBufferBytes = std::size_t{1} << 20;

}  // namespace

BinaryPlyFile::BinaryPlyFile(const std::filesystem::path& path, std::string_view comment, std::size_t vertex_count,
                             std::span<const std::string_view> properties)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc), vertex_count_(vertex_count) {
  static_assert(std::endian::native == std::endian::little);
  if (!out_) throw IoError(path_.string() + ": cannot create file");
  out_ << "ply\nformat binary_little_endian 1.0\ncomment " << comment << "\nelement vertex " << vertex_count << "\n";
  for (const std::string_view p : properties) out_ << "property " << p << "\n";
  out_ << "end_header\n";
  buffer_.reserve(kBufferBytes);
}

void BinaryPlyFile::append(std::span<const char> record) {
  buffer_.insert(buffer_.end(), record.begin(), record.end());
  ++appended_;
  if (buffer_.size() >= kBufferBytes) flush_buffer();
}

void BinaryPlyFile::flush_buffer() {
  out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  buffer_.clear();
  if (!out_) throw IoError(path_.string() + ": write failed (disk full?)");
}

void BinaryPlyFile::finish() {
  if (appended_ != vertex_count_) {
    throw IoError(path_.string() + ": " + std::to_string(appended_) + " records written for a header of " +
                  std::to_string(vertex_count_));
  }
  flush_buffer();
  out_.close();
  if (!out_) throw IoError(path_.string() + ": write failed on close (disk full?)");
}

void write_voxels_ply(const std::filesystem::path& path, std::span<const NewVoxel> voxels) {
  constexpr std::array<std::string_view, 4> kProperties = {"float x", "float y", "float z", "float intensity"};
  BinaryPlyFile ply(path, "terrascope registered voxels, ENU metres", voxels.size(), kProperties);
  for (const NewVoxel& v : voxels) {
    const std::array<float, 4> rec = {v.x_m, v.y_m, v.z_m, v.intensity};
    ply.append({reinterpret_cast<const char*>(rec.data()), sizeof rec});
  }
  ply.finish();
}

}  // namespace terrascope
