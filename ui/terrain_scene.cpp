#include "ui/terrain_scene.hpp"

#include <algorithm>
#include <cmath>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCubeSource.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkLookupTable.h>
#include <vtkMatrix4x4.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkTexture.h>
#include <vtkUnsignedCharArray.h>

#include "core/export/export_colors.hpp"  // uncolored voxels
#include "core/terrain/node_texture.hpp"

namespace terrascope::ui {
namespace {

// Ground no camera has seen: a muted slate in the view (the exports' magenta would drown the
// picture, as most ground is seen by the LiDAR long before a camera looks at it).
constexpr std::array<std::uint8_t, 3> kUnseenGroundRgb = {74, 82, 98};
constexpr std::size_t kChunkCapacity = 1 << 16;  // voxels per point actor: one batch re-uploads ≤ 1 MiB
constexpr std::array<double, 3> kGroundClassRgb = {0.62, 0.52, 0.36};
constexpr std::array<std::uint8_t, 3> kNongroundClassRgb = {40, 170, 60};

vtkSmartPointer<vtkMatrix4x4> to_vtk(const Eigen::Isometry3d& T) {
  auto m = vtkSmartPointer<vtkMatrix4x4>::New();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m->SetElement(r, c, T.matrix()(r, c));
  }
  return m;
}

std::array<std::uint8_t, 3> voxel_rgb(const ColoredVoxel& v) {
  if (v.color_quality == 0) return uncolored_voxel_rgb(v.cls);
  return {v.r, v.g, v.b};
}

}  // namespace

struct TerrainScene::NodeActor {
  vtkSmartPointer<vtkPolyData> poly = vtkSmartPointer<vtkPolyData>::New();
  vtkSmartPointer<vtkPolyDataMapper> mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  vtkSmartPointer<vtkActor> actor = vtkSmartPointer<vtkActor>::New();
  vtkSmartPointer<vtkImageData> image;
  vtkSmartPointer<vtkTexture> texture;
  bool has_mesh = false;
};

// A fixed-size run of voxels: all of them kept here, the drawn ones (every stride-th of the
// scene) in the VTK arrays, so that a point budget also shrinks what the GPU transforms.
struct TerrainScene::VoxelChunk {
  struct Point {
    float x, y, z;
    std::array<std::uint8_t, 3> rgb;
  };
  std::size_t first = 0;  // the scene index of its first voxel
  std::vector<Point> all;
  vtkSmartPointer<vtkPoints> points;
  vtkSmartPointer<vtkUnsignedCharArray> rgb, cls;
  vtkSmartPointer<vtkCellArray> verts;
  vtkSmartPointer<vtkPolyData> poly = vtkSmartPointer<vtkPolyData>::New();
  vtkSmartPointer<vtkPolyDataMapper> mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  vtkSmartPointer<vtkActor> actor = vtkSmartPointer<vtkActor>::New();

  void reset_drawn() {
    points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToFloat();
    rgb = vtkSmartPointer<vtkUnsignedCharArray>::New();
    rgb->SetName("rgb");
    rgb->SetNumberOfComponents(3);
    cls = vtkSmartPointer<vtkUnsignedCharArray>::New();
    cls->SetName("class");
    cls->SetNumberOfComponents(3);
    verts = vtkSmartPointer<vtkCellArray>::New();
    poly->SetPoints(points);
    poly->SetVerts(verts);
    poly->GetPointData()->Initialize();
    poly->GetPointData()->AddArray(rgb);
    poly->GetPointData()->AddArray(cls);
  }
  void draw(const Point& p) {
    const vtkIdType id = points->InsertNextPoint(p.x, p.y, p.z);
    rgb->InsertNextTuple3(p.rgb[0], p.rgb[1], p.rgb[2]);
    cls->InsertNextTuple3(kNongroundClassRgb[0], kNongroundClassRgb[1], kNongroundClassRgb[2]);
    verts->InsertNextCell(1, &id);
  }
  void modified() {
    points->Modified();
    rgb->Modified();
    cls->Modified();
    verts->Modified();
    poly->Modified();
  }
};

TerrainScene::TerrainScene(vtkRenderer* renderer, double node_size_m) : renderer_(renderer), node_size_m_(node_size_m) {
  renderer_->SetBackground(0.11, 0.13, 0.16);
  renderer_->SetBackground2(0.32, 0.38, 0.45);
  renderer_->GradientBackgroundOn();

  trajectory_ = vtkSmartPointer<vtkPolyData>::New();
  trajectory_->SetPoints(vtkSmartPointer<vtkPoints>::New());
  trajectory_->SetLines(vtkSmartPointer<vtkCellArray>::New());
  auto trajectory_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  trajectory_mapper->SetInputData(trajectory_);
  trajectory_actor_ = vtkSmartPointer<vtkActor>::New();
  trajectory_actor_->SetMapper(trajectory_mapper);
  trajectory_actor_->GetProperty()->SetColor(1.0, 0.85, 0.1);
  trajectory_actor_->GetProperty()->SetLineWidth(2.0);
  trajectory_actor_->GetProperty()->LightingOff();
  renderer_->AddActor(trajectory_actor_);

  // The robot: a vehicle-sized box below the LiDAR, in the LiDAR frame (x forward, z up).
  vtkNew<vtkCubeSource> body;
  body->SetXLength(2.6);
  body->SetYLength(1.5);
  body->SetZLength(1.1);
  body->SetCenter(-0.3, 0.0, -1.15);
  auto robot_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  robot_mapper->SetInputConnection(body->GetOutputPort());
  robot_actor_ = vtkSmartPointer<vtkActor>::New();
  robot_actor_->SetMapper(robot_mapper);
  robot_actor_->GetProperty()->SetColor(1.0, 0.45, 0.05);
  robot_actor_->VisibilityOff();
  renderer_->AddActor(robot_actor_);

  frusta_ = vtkSmartPointer<vtkPolyData>::New();
  auto frusta_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  frusta_mapper->SetInputData(frusta_);
  frusta_actor_ = vtkSmartPointer<vtkActor>::New();
  frusta_actor_->SetMapper(frusta_mapper);
  frusta_actor_->GetProperty()->SetColor(0.3, 0.9, 1.0);
  frusta_actor_->GetProperty()->LightingOff();
  renderer_->AddActor(frusta_actor_);
}

TerrainScene::~TerrainScene() = default;

void TerrainScene::show_sweep(const std::vector<LidarPoint>& points) {
  if (!sweep_) {
    sweep_ = vtkSmartPointer<vtkPolyData>::New();
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(sweep_);
    mapper->SetScalarModeToUsePointFieldData();
    mapper->SelectColorArray("rgb");
    mapper->SetColorModeToDirectScalars();
    mapper->ScalarVisibilityOn();
    sweep_actor_ = vtkSmartPointer<vtkActor>::New();
    sweep_actor_->SetMapper(mapper);
    sweep_actor_->GetProperty()->SetPointSize(2.0F);
    sweep_actor_->GetProperty()->LightingOff();
    renderer_->AddActor(sweep_actor_);
  }
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToFloat();
  auto rgb = vtkSmartPointer<vtkUnsignedCharArray>::New();
  rgb->SetName("rgb");
  rgb->SetNumberOfComponents(3);
  auto verts = vtkSmartPointer<vtkCellArray>::New();
  for (const LidarPoint& p : points) {
    const vtkIdType id = pts->InsertNextPoint(p.x_m, p.y_m, p.z_m);
    // Reflectance (the byte / 255) on a blue → green → yellow → red scale.
    const float r = std::clamp(p.intensity, 0.0F, 1.0F);
    const float red = std::clamp(2.0F * r - 0.5F, 0.0F, 1.0F);
    const float green = r < 0.75F ? std::min(1.0F, 2.0F * r) : 4.0F * (1.0F - r);
    const float blue = std::clamp(1.0F - 2.0F * r, 0.0F, 1.0F);
    rgb->InsertNextTuple3(255.0F * red, 255.0F * green, 55.0F + 200.0F * blue);
    verts->InsertNextCell(1, &id);
  }
  sweep_->SetPoints(pts);
  sweep_->SetVerts(verts);
  sweep_->GetPointData()->Initialize();
  sweep_->GetPointData()->AddArray(rgb);
  sweep_->Modified();
  sweep_actor_->SetVisibility(!points.empty());
  counts_.sweep_points = points.size();
  if (!points.empty() && !sweep_framed_) {
    // The sensor at the origin, seen from behind and above (x forward, z up), as a
    // Velodyne viewer opens.
    sweep_framed_ = true;
    vtkCamera* camera = renderer_->GetActiveCamera();
    camera->SetFocalPoint(8.0, 0.0, 0.0);
    camera->SetPosition(-32.0, 0.0, 30.0);
    camera->SetViewUp(0.0, 0.0, 1.0);
    renderer_->ResetCameraClippingRange();
  }
}

void TerrainScene::clear() {
  for (auto& [key, node] : nodes_) renderer_->RemoveActor(node->actor);
  nodes_.clear();
  for (auto& chunk : chunks_) renderer_->RemoveActor(chunk->actor);
  chunks_.clear();
  stride_ = 1;
  trajectory_->SetPoints(vtkSmartPointer<vtkPoints>::New());
  trajectory_->SetLines(vtkSmartPointer<vtkCellArray>::New());
  trajectory_->Modified();
  counts_ = {};
  if (sweep_) show_sweep({});
  sweep_framed_ = false;
  min_z_ = 1e9F;
  max_z_ = -1e9F;
}

TerrainScene::NodeActor& TerrainScene::node_actor(NodeKey key) {
  auto& slot = nodes_[key];
  if (!slot) {
    slot = std::make_unique<NodeActor>();
    slot->mapper->SetInputData(slot->poly);
    slot->actor->SetMapper(slot->mapper);
    slot->actor->GetProperty()->SetAmbient(0.35);
    slot->actor->GetProperty()->SetDiffuse(0.75);
    renderer_->AddActor(slot->actor);
    ++counts_.nodes;
  }
  return *slot;
}

void TerrainScene::update_mesh(const NodeMesh& mesh) {
  NodeActor& node = node_actor(mesh.key);
  const auto n = static_cast<vtkIdType>(mesh.positions_m.size());
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(n);
  auto tcoords = vtkSmartPointer<vtkFloatArray>::New();
  tcoords->SetName("uv");
  tcoords->SetNumberOfComponents(2);
  tcoords->SetNumberOfTuples(n);
  auto rgb = vtkSmartPointer<vtkUnsignedCharArray>::New();
  rgb->SetName("rgb");
  rgb->SetNumberOfComponents(3);
  rgb->SetNumberOfTuples(n);
  auto height = vtkSmartPointer<vtkFloatArray>::New();
  height->SetName("height");
  height->SetNumberOfTuples(n);
  const double x0 = mesh.key.x * node_size_m_, y0 = mesh.key.y * node_size_m_;
  for (vtkIdType i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = mesh.positions_m[static_cast<std::size_t>(i)];
    points->SetPoint(i, p.x(), p.y(), p.z());
    tcoords->SetTuple2(i, (double{p.x()} - x0) / node_size_m_, (double{p.y()} - y0) / node_size_m_);
    const auto& c = mesh.colors[static_cast<std::size_t>(i)];
    const bool seen = c[3] != 0;
    rgb->SetTuple3(i, seen ? c[0] : kUnseenGroundRgb[0], seen ? c[1] : kUnseenGroundRgb[1],
                   seen ? c[2] : kUnseenGroundRgb[2]);
    height->SetValue(i, p.z());
    min_z_ = std::min(min_z_, p.z());
    max_z_ = std::max(max_z_, p.z());
  }
  auto triangles = vtkSmartPointer<vtkCellArray>::New();
  triangles->AllocateExact(static_cast<vtkIdType>(mesh.indices.size() / 3), static_cast<vtkIdType>(mesh.indices.size()));
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const vtkIdType ids[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
    triangles->InsertNextCell(3, ids);
  }
  node.poly->SetPoints(points);
  node.poly->SetPolys(triangles);
  node.poly->GetPointData()->SetTCoords(tcoords);
  node.poly->GetPointData()->AddArray(rgb);
  node.poly->GetPointData()->AddArray(height);
  node.poly->Modified();
  node.has_mesh = true;
  apply_coloring(node);
}

void TerrainScene::update_texture(NodeKey key, const std::vector<std::uint32_t>& texels) {
  NodeActor& node = node_actor(key);
  if (!node.image) {
    node.image = vtkSmartPointer<vtkImageData>::New();
    node.image->SetDimensions(kTextureSide, kTextureSide, 1);
    node.image->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
    node.texture = vtkSmartPointer<vtkTexture>::New();
    node.texture->SetInputData(node.image);
    node.texture->InterpolateOn();
    node.texture->EdgeClampOn();
    node.texture->RepeatOff();
    ++counts_.textured_nodes;
  }
  // Texel row 0 is the node's south edge, as is the image's first row (v = 0).
  auto* out = static_cast<std::uint8_t*>(node.image->GetScalarPointer());
  for (std::size_t i = 0; i < texels.size(); ++i) {
    const std::uint32_t t = texels[i];
    const bool seen = texel_quality(t) != 0;
    out[3 * i + 0] = seen ? texel_r(t) : kUnseenGroundRgb[0];
    out[3 * i + 1] = seen ? texel_g(t) : kUnseenGroundRgb[1];
    out[3 * i + 2] = seen ? texel_b(t) : kUnseenGroundRgb[2];
  }
  node.image->Modified();
  apply_coloring(node);
}

void TerrainScene::apply_coloring(NodeActor& node) {
  vtkPolyDataMapper* m = node.mapper;
  node.actor->SetTexture(nullptr);
  node.actor->GetProperty()->SetColor(1.0, 1.0, 1.0);
  switch (coloring_) {
    case GroundColoring::kTexture:
      if (node.texture) {
        m->ScalarVisibilityOff();
        node.actor->SetTexture(node.texture);
        break;
      }
      // A node no camera has painted yet shows its color mesh.
      [[fallthrough]];
    case GroundColoring::kColorMesh:
      m->ScalarVisibilityOn();
      m->SetScalarModeToUsePointFieldData();
      m->SelectColorArray("rgb");
      m->SetColorModeToDirectScalars();
      break;
    case GroundColoring::kHeight: {
      m->ScalarVisibilityOn();
      m->SetScalarModeToUsePointFieldData();
      m->SelectColorArray("height");
      m->SetColorModeToMapScalars();
      m->SetScalarRange(min_z_, std::max(max_z_, min_z_ + 1.0F));
      break;
    }
    case GroundColoring::kClass:
      m->ScalarVisibilityOff();
      node.actor->GetProperty()->SetColor(kGroundClassRgb[0], kGroundClassRgb[1], kGroundClassRgb[2]);
      break;
  }
}

void TerrainScene::set_coloring(GroundColoring coloring) {
  coloring_ = coloring;
  for (auto& [key, node] : nodes_) apply_coloring(*node);
  for (auto& chunk : chunks_) {
    chunk->mapper->SelectColorArray(coloring == GroundColoring::kClass ? "class" : "rgb");
    chunk->mapper->Modified();
  }
}

void TerrainScene::set_voxels_visible(bool visible) {
  voxels_visible_ = visible;
  for (auto& chunk : chunks_) chunk->actor->SetVisibility(visible);
}

void TerrainScene::set_point_budget(std::size_t points) {
  point_budget_ = points;
  update_stride();
}

void TerrainScene::update_stride() {
  const std::size_t stride =
      point_budget_ == 0 || counts_.voxels <= point_budget_ ? 1 : (counts_.voxels + point_budget_ - 1) / point_budget_;
  if (stride == stride_) return;
  stride_ = stride;
  counts_.voxels_drawn = 0;
  for (auto& chunk : chunks_) {
    chunk->reset_drawn();
    for (std::size_t i = 0; i < chunk->all.size(); ++i) {
      if ((chunk->first + i) % stride_ != 0) continue;
      chunk->draw(chunk->all[i]);
      ++counts_.voxels_drawn;
    }
    chunk->modified();
  }
}

void TerrainScene::add_voxels(const std::vector<ColoredVoxel>& voxels) {
  std::size_t next = 0;
  while (next < voxels.size()) {
    if (chunks_.empty() || chunks_.back()->all.size() >= kChunkCapacity) {
      auto chunk = std::make_unique<VoxelChunk>();
      chunk->first = counts_.voxels + next;
      chunk->all.reserve(kChunkCapacity);
      chunk->reset_drawn();
      chunk->mapper->SetInputData(chunk->poly);
      chunk->mapper->ScalarVisibilityOn();
      chunk->mapper->SetScalarModeToUsePointFieldData();
      chunk->mapper->SelectColorArray(coloring_ == GroundColoring::kClass ? "class" : "rgb");
      chunk->mapper->SetColorModeToDirectScalars();
      chunk->actor->SetMapper(chunk->mapper);
      chunk->actor->GetProperty()->SetPointSize(3.0F);
      chunk->actor->GetProperty()->LightingOff();
      chunk->actor->SetVisibility(voxels_visible_);
      renderer_->AddActor(chunk->actor);
      chunks_.push_back(std::move(chunk));
    }
    VoxelChunk& chunk = *chunks_.back();
    const std::size_t end = std::min(voxels.size(), next + (kChunkCapacity - chunk.all.size()));
    for (; next < end; ++next) {
      const ColoredVoxel& v = voxels[next];
      chunk.all.push_back({v.x_m, v.y_m, v.z_m, voxel_rgb(v)});
      if ((counts_.voxels + next) % stride_ == 0) {
        chunk.draw(chunk.all.back());
        ++counts_.voxels_drawn;
      }
    }
    chunk.modified();
  }
  counts_.voxels += voxels.size();
  update_stride();
}

void TerrainScene::append_trajectory(const Eigen::Vector3d& p) {
  vtkPoints* points = trajectory_->GetPoints();
  const vtkIdType id = points->InsertNextPoint(p.x(), p.y(), p.z());
  if (id > 0) {
    const vtkIdType segment[2] = {id - 1, id};
    trajectory_->GetLines()->InsertNextCell(2, segment);
  }
  points->Modified();
  trajectory_->GetLines()->Modified();
  trajectory_->Modified();
}

void TerrainScene::apply(const TerrainDelta& delta) {
  for (const NodeMesh& mesh : delta.meshes) update_mesh(mesh);
  for (const TextureUpdate& t : delta.textures) {
    if (t.texels) update_texture(t.key, *t.texels);
  }
  add_voxels(delta.nonground);
  counts_.ground_voxels += delta.ground_voxels;
  if (!delta.sweep.empty() || sweep_) show_sweep(delta.sweep);
  if (delta.T_world_lidar) {
    append_trajectory(delta.T_world_lidar->translation());
    set_robot(*delta.T_world_lidar);
  }
}

void TerrainScene::show(const TerrainState& state, const std::vector<Eigen::Vector3d>& trajectory) {
  clear();
  for (const auto& [key, node] : state.mdb.nodes()) update_mesh(state.mdb.build_mesh(key));
  for (const auto& [key, texture] : state.tdb.textures()) {
    if (texture.revision > 0) update_texture(key, texture.texels);
  }
  add_voxels(state.nonground);
  counts_.ground_voxels = state.ground_voxels;
  for (const Eigen::Vector3d& p : trajectory) append_trajectory(p);
  if (state.pose && state.pose->T_world_lidar) set_robot(*state.pose->T_world_lidar);
}

void TerrainScene::set_robot(const Eigen::Isometry3d& T_world_lidar) {
  robot_ = T_world_lidar;
  robot_actor_->SetUserMatrix(to_vtk(T_world_lidar));
  robot_actor_->VisibilityOn();
  update_frusta();
  follow_robot();
}

void TerrainScene::update_frusta() {
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  if (rig_ && robot_) {
    constexpr double kDepth = 3.0;  // metres drawn along each camera's view
    for (const CameraCalibration& cam : rig_->cameras) {
      if (cam.width_px <= 0 || cam.height_px <= 0) continue;
      const Eigen::Isometry3d T_world_cam = *robot_ * cam.T_cam_lidar.inverse();
      const Eigen::Matrix3d K_inv = cam.K.inverse();
      const vtkIdType apex = points->InsertNextPoint(T_world_cam.translation().data());
      std::array<vtkIdType, 4> corner{};
      const std::array<Eigen::Vector2d, 4> px = {Eigen::Vector2d(0, 0), Eigen::Vector2d(cam.width_px, 0),
                                                 Eigen::Vector2d(cam.width_px, cam.height_px),
                                                 Eigen::Vector2d(0, cam.height_px)};
      for (std::size_t i = 0; i < 4; ++i) {
        const Eigen::Vector3d ray = K_inv * Eigen::Vector3d(px[i].x(), px[i].y(), 1.0);
        const Eigen::Vector3d p = T_world_cam * (ray * kDepth);
        corner[i] = points->InsertNextPoint(p.data());
        const vtkIdType edge[2] = {apex, corner[i]};
        lines->InsertNextCell(2, edge);
      }
      for (std::size_t i = 0; i < 4; ++i) {
        const vtkIdType edge[2] = {corner[i], corner[(i + 1) % 4]};
        lines->InsertNextCell(2, edge);
      }
    }
  }
  frusta_->SetPoints(points);
  frusta_->SetLines(lines);
  frusta_->Modified();
}

void TerrainScene::set_camera_mode(CameraMode mode) {
  camera_mode_ = mode;
  follow_robot();
}

void TerrainScene::follow_robot() {
  if (!robot_ || camera_mode_ == CameraMode::kOrbit) return;
  vtkCamera* camera = renderer_->GetActiveCamera();
  const Eigen::Vector3d p = robot_->translation();
  Eigen::Vector3d forward = robot_->linear().col(0);
  forward.z() = 0.0;
  if (forward.norm() < 1e-6) forward = Eigen::Vector3d::UnitX();
  forward.normalize();
  if (camera_mode_ == CameraMode::kTop) {
    camera->SetFocalPoint(p.x(), p.y(), p.z());
    camera->SetPosition(p.x(), p.y(), p.z() + 70.0);
    camera->SetViewUp(forward.x(), forward.y(), 0.0);
  } else {
    const Eigen::Vector3d eye = p - 22.0 * forward + Eigen::Vector3d(0, 0, 14.0);
    const Eigen::Vector3d look = p + 12.0 * forward;
    camera->SetFocalPoint(look.x(), look.y(), look.z() - 1.5);
    camera->SetPosition(eye.x(), eye.y(), eye.z());
    camera->SetViewUp(0.0, 0.0, 1.0);
  }
  renderer_->ResetCameraClippingRange();
}

void TerrainScene::reset_camera() {
  renderer_->ResetCamera();
  renderer_->ResetCameraClippingRange();
}

}  // namespace terrascope::ui
