#pragma once
// What the terrain view draws (docs/architecture.md §7–8), as VTK actors on the GUI thread: one
// textured mesh per MDB node (TDB texture, color mesh, height or class colours), the PDB voxels
// as coloured points in fixed-size chunks (a batch re-uploads only the chunk it grew), the
// robot, its trajectory and its camera frusta. apply() takes one batch's delta; show() replaces
// everything with the terrain of a past time (timeline scrubbing).

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Geometry>
#include <vtkSmartPointer.h>

#include "core/geometry/calibration.hpp"
#include "core/geometry/node_key.hpp"
#include "core/store/terrain_at_time.hpp"
#include "core/terrain/terrain_delta.hpp"

class vtkActor;
class vtkPolyData;
class vtkRenderer;
class vtkTexture;
class vtkPoints;
class vtkUnsignedCharArray;
class vtkCellArray;

namespace terrascope::ui {

enum class GroundColoring : std::uint8_t { kTexture, kColorMesh, kHeight, kClass };
enum class CameraMode : std::uint8_t { kTop, kChase, kOrbit };

struct SceneCounts {
  std::size_t nodes = 0;
  std::size_t textured_nodes = 0;
  std::size_t voxels = 0;        // nonground voxels in the scene
  std::size_t voxels_drawn = 0;  // of which drawn (the point budget keeps every k-th)
  std::size_t ground_voxels = 0;  // ground voxels registered (drawn as the mesh)
  std::size_t sweep_points = 0;   // points of the sensor-frame sweep shown (a batch without pose)
};

class TerrainScene {
 public:
  explicit TerrainScene(vtkRenderer* renderer, double node_size_m = 12.8);
  ~TerrainScene();
  TerrainScene(const TerrainScene&) = delete;
  TerrainScene& operator=(const TerrainScene&) = delete;

  void apply(const TerrainDelta& delta);
  void show(const TerrainState& state, const std::vector<Eigen::Vector3d>& trajectory);
  void clear();

  void set_coloring(GroundColoring coloring);
  GroundColoring coloring() const { return coloring_; }
  void set_voxels_visible(bool visible);
  // At most this many voxels are drawn (0: all): beyond it every k-th is, k growing with the
  // map. Software GL draws ~4 M points/s here (benchmark render/*).
  void set_point_budget(std::size_t points);
  std::size_t point_budget() const { return point_budget_; }
  bool voxels_visible() const { return voxels_visible_; }
  void set_camera_mode(CameraMode mode);
  CameraMode camera_mode() const { return camera_mode_; }
  void set_rig(std::shared_ptr<const RigCalibration> rig) { rig_ = std::move(rig); }
  void set_robot(const Eigen::Isometry3d& T_world_lidar);
  // Moves the VTK camera for the top and chase modes (free orbit leaves it to the mouse).
  void follow_robot();
  void reset_camera();

  const SceneCounts& counts() const { return counts_; }
  std::optional<Eigen::Isometry3d> robot() const { return robot_; }

 private:
  struct NodeActor;
  struct VoxelChunk;
  NodeActor& node_actor(NodeKey key);
  void update_mesh(const NodeMesh& mesh);
  void update_texture(NodeKey key, const std::vector<std::uint32_t>& texels);
  void apply_coloring(NodeActor& node);
  void add_voxels(const std::vector<ColoredVoxel>& voxels);
  void show_sweep(const std::vector<LidarPoint>& points);  // sensor frame; empty hides it
  void update_stride();  // after the voxel count or the budget changed: rebuilds what is drawn
  void append_trajectory(const Eigen::Vector3d& p);
  void update_frusta();

  vtkRenderer* renderer_;
  double node_size_m_;
  GroundColoring coloring_ = GroundColoring::kTexture;
  bool voxels_visible_ = true;
  std::size_t point_budget_ = 0;
  std::size_t stride_ = 1;  // every stride_-th voxel is drawn
  CameraMode camera_mode_ = CameraMode::kChase;
  std::map<NodeKey, std::unique_ptr<NodeActor>> nodes_;
  std::vector<std::unique_ptr<VoxelChunk>> chunks_;
  vtkSmartPointer<vtkPolyData> trajectory_;
  vtkSmartPointer<vtkActor> trajectory_actor_;
  vtkSmartPointer<vtkActor> robot_actor_;
  vtkSmartPointer<vtkPolyData> frusta_;
  vtkSmartPointer<vtkActor> frusta_actor_;
  vtkSmartPointer<vtkPolyData> sweep_;
  vtkSmartPointer<vtkActor> sweep_actor_;
  bool sweep_framed_ = false;  // the camera was fitted to the first sweep
  std::shared_ptr<const RigCalibration> rig_;
  std::optional<Eigen::Isometry3d> robot_;
  SceneCounts counts_;
  float min_z_ = 1e9F, max_z_ = -1e9F;  // of the ground, for height colours
};

}  // namespace terrascope::ui
