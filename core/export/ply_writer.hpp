#pragma once
// A small binary little-endian PLY writer for registered voxels (our own: PCL's I/O library
// would pull VTK into core), and the file writer the PLY exports share.

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <span>
#include <string_view>
#include <vector>

#include "core/geometry/voxel_key.hpp"

namespace terrascope {

// Writes one vertex per voxel: float x, y, z (world ENU, metres) and float intensity (the
// first point's reflectance). Throws IoError naming the file when it cannot be written.
void write_voxels_ply(const std::filesystem::path& path, std::span<const NewVoxel> voxels);

// One binary little-endian PLY file with a single "vertex" element of fixed-size records.
// The constructor writes the header ("float x", "uchar red", … one entry per property, in
// record order); append() takes each record's packed bytes in order; finish() checks that
// vertex_count records came and that every byte reached the disk (after writing and after
// closing). Every failure is an IoError naming the file.
class BinaryPlyFile {
 public:
  BinaryPlyFile(const std::filesystem::path& path, std::string_view comment, std::size_t vertex_count,
                std::span<const std::string_view> properties);
  void append(std::span<const char> record);
  void finish();

 private:
  void flush_buffer();

  std::filesystem::path path_;
  std::ofstream out_;
  std::vector<char> buffer_;
  std::size_t vertex_count_ = 0;
  std::size_t appended_ = 0;
};

}  // namespace terrascope
