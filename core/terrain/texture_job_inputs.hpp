#pragma once
// What the terrain builder puts into a texture job besides vertex visibility (core/terrain/texture_job.hpp,
// docs/architecture.md §4–5): the batch's images shared by its jobs, the smoothed height grid the
// texels are projected from, and the views in the node's local frame.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/geometry/node_key.hpp"
#include "core/terrain/image_colorizer.hpp"
#include "core/terrain/texture_job.hpp"

namespace terrascope {

// The images of the views (continuous copies where a view's is not), with id `id`.
std::shared_ptr<const TextureImages> texture_images(const BatchViews& views, std::uint64_t id);

// The heights texels are projected from (a kJobGridSide² grid, kNoHeight for holes): each
// vertex the mean of itself and its measured neighbours within `radius` cells ((2r + 1)²
// window) that are within 0.1 m of it (not across kerbs and steps).
void smooth_job_heights(std::vector<float>& heights, int radius);

// One view per camera (in order) for a job whose grid starts at cell `origin`, cells of
// `cell_size_m`: sets job.origin_m and appends to job.views each camera's projection and
// centre relative to it, its principal point and corner radius.
void set_job_views(TextureJob& job, std::span<const CameraView> cameras, CellKey origin, double cell_size_m);

}  // namespace terrascope
