#include "core/link/robot_profile.hpp"

#include <fstream>
#include <sstream>

#include <toml++/toml.h>

#include "core/base/error.hpp"

namespace terrascope {
namespace {

class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const toml::node* at, const std::string& key, const std::string& why) const {
    std::string where = origin_;
    if (at != nullptr && at->source().begin) where += ":" + std::to_string(at->source().begin.line);
    throw ConfigError(where + ": " + key + ": " + why);
  }

  const toml::table& table(const toml::table& parent, const std::string& key) const {
    const toml::table* t = parent[key].as_table();
    if (t == nullptr) fail(&parent, key, "missing, or not a table");
    return *t;
  }

  double number(const toml::table& t, const std::string& key, const std::string& path) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) fail(&t, path + key, "missing");
    if (const auto v = n->value<double>()) {
      if (std::isfinite(*v)) return *v;
    }
    fail(n, path + key, "not a finite number");
  }

  std::string text(const toml::table& t, const std::string& key, const std::string& path,
                   std::optional<std::string> fallback = std::nullopt) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (fallback) return *fallback;
      fail(&t, path + key, "missing");
    }
    if (const auto v = n->value<std::string>()) return *v;
    fail(n, path + key, "not a string");
  }

  std::uint16_t port(const toml::table& t, const std::string& key, std::uint16_t fallback) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return fallback;
    // An integer node only: toml++ converts a float to an integer without a range check.
    const toml::value<std::int64_t>* v = n->as_integer();
    if (v == nullptr || v->get() < 1 || v->get() > 65535) fail(n, "link." + key, "not a port (1–65535)");
    return static_cast<std::uint16_t>(v->get());
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vector(const toml::table& t, const std::string& key, const std::string& path) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) fail(&t, path + key, "missing");
    const toml::array* a = n->as_array();
    if (a == nullptr || a->size() != N) fail(n, path + key, "not an array of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) {
      const auto v = (*a)[static_cast<std::size_t>(i)].value<double>();
      if (!v || !std::isfinite(*v)) fail(n, path + key, "not an array of " + std::to_string(N) + " finite numbers");
      out[i] = *v;
    }
    return out;
  }

  // A pose table: translation_m = [x, y, z], rotation = [[r00, r01, r02], [...], [...]].
  Eigen::Isometry3d pose(const toml::table& parent, const std::string& key, const std::string& path) const {
    const toml::table& t = table(parent, key);
    const std::string here = path + key + ".";
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = vector<3>(t, "translation_m", here);
    const toml::node* r = t.get("rotation");
    const toml::array* rows = r != nullptr ? r->as_array() : nullptr;
    if (rows == nullptr || rows->size() != 3) fail(r != nullptr ? r : &t, here + "rotation", "not 3 rows of 3 numbers");
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i) {
      const toml::array* row = (*rows)[static_cast<std::size_t>(i)].as_array();
      if (row == nullptr || row->size() != 3) fail(r, here + "rotation", "not 3 rows of 3 numbers");
      for (int j = 0; j < 3; ++j) {
        const auto v = (*row)[static_cast<std::size_t>(j)].value<double>();
        if (!v || !std::isfinite(*v)) fail(r, here + "rotation", "not 3 rows of 3 finite numbers");
        m(i, j) = *v;
      }
    }
    try {
      T.linear() = nearest_rotation(m, here + "rotation");
    } catch (const CalibrationError& e) {
      fail(r, here + "rotation", e.what());
    }
    return T;
  }

 private:
  std::string origin_;
};

toml::array array_of(const Eigen::Vector3d& v) { return toml::array{v.x(), v.y(), v.z()}; }

toml::table pose_table(const Eigen::Isometry3d& T) {
  toml::array rows;
  for (int i = 0; i < 3; ++i) rows.push_back(toml::array{T.linear()(i, 0), T.linear()(i, 1), T.linear()(i, 2)});
  return toml::table{{"translation_m", array_of(T.translation())}, {"rotation", rows}};
}

}  // namespace

RigCalibration RobotProfile::rig() const {
  RigCalibration r = rig_imu;
  r.T_imu_lidar.translation() -= lever_arm_m;
  return r;
}

RobotProfile parse_robot_profile(std::string_view text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    throw ConfigError(origin + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  const Reader read(origin);
  RobotProfile p;
  const toml::table& robot = read.table(root, "robot");
  p.name = read.text(robot, "name", "robot.");
  if (p.name.empty() || p.name.size() > 255) read.fail(robot.get("name"), "robot.name", "not 1 to 255 bytes long");
  const toml::table& link = read.table(root, "link");
  p.host = read.text(link, "host", "link.");
  p.ports.lidar = read.port(link, "lidar_port", p.ports.lidar);
  p.ports.position = read.port(link, "position_port", p.ports.position);
  p.ports.nav = read.port(link, "nav_port", p.ports.nav);
  p.ports.stream = read.port(link, "stream_port", p.ports.stream);
  p.ports.command = read.port(link, "command_port", p.ports.command);
  // "command_key_file": its name when it signed the commands only.
  p.key_file = read.text(link, "key_file", "link.", read.text(link, "command_key_file", "link.", std::string()));

  const toml::table& lidar = read.table(root, "lidar");
  const std::string model = read.text(lidar, "model", "lidar.");
  if (model == to_string(VelodyneModel::kHdl32e)) {
    p.lidar_model = VelodyneModel::kHdl32e;
  } else if (model == to_string(VelodyneModel::kVlp16)) {
    p.lidar_model = VelodyneModel::kVlp16;
  } else {
    read.fail(lidar.get("model"), "lidar.model", "\"" + model + "\" is not HDL-32E or VLP-16");
  }
  p.rig_imu.T_imu_lidar = read.pose(lidar, "T_imu_lidar", "lidar.");
  p.sensor_host = read.text(lidar, "sensor_address", "lidar.", std::string());

  if (const toml::table* nav = root["navigation"].as_table()) p.lever_arm_m = read.vector<3>(*nav, "lever_arm_m", "navigation.");

  if (const toml::node* cams = root.get("camera")) {
    const toml::array* list = cams->as_array();
    if (list == nullptr || !list->is_array_of_tables()) read.fail(cams, "camera", "not an array of tables ([[camera]])");
    for (std::size_t i = 0; i < list->size(); ++i) {
      const toml::table& c = *(*list)[i].as_table();
      const std::string path = "camera[" + std::to_string(i) + "].";
      CameraCalibration cam;
      cam.name = read.text(c, "name", path);
      const double w = read.number(c, "width_px", path), h = read.number(c, "height_px", path);
      if (w < 1 || h < 1 || w > 65535 || h > 65535 || w != std::floor(w) || h != std::floor(h)) {
        read.fail(&c, path + "width_px", "the image size is not a positive whole number of pixels (at most 65535 a side)");
      }
      if (w * h > kMaxCameraPixels) {
        read.fail(&c, path + "width_px", "the image has more than " + std::to_string(kMaxCameraPixels) +
                                             " pixels (8192 × 8192): no camera the link carries is that large");
      }
      cam.width_px = static_cast<int>(w);
      cam.height_px = static_cast<int>(h);
      const Eigen::Vector4d k = read.vector<4>(c, "fx_fy_cx_cy", path);
      if (k[0] <= 0.0 || k[1] <= 0.0) read.fail(c.get("fx_fy_cx_cy"), path + "fx_fy_cx_cy", "focal lengths must be > 0");
      cam.K << k[0], 0.0, k[2], 0.0, k[1], k[3], 0.0, 0.0, 1.0;
      cam.T_cam_lidar = read.pose(c, "T_cam_lidar", path);
      p.rig_imu.cameras.push_back(std::move(cam));
    }
  }
  return p;
}

RobotProfile read_robot_profile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open the robot profile");
  std::ostringstream text;
  text << in.rdbuf();
  RobotProfile p = parse_robot_profile(text.str(), path.string());
  if (!p.key_file.empty() && p.key_file.is_relative()) p.key_file = path.parent_path() / p.key_file;
  return p;
}

std::string format_robot_profile(const RobotProfile& p) {
  toml::table root;
  root.insert("robot", toml::table{{"name", p.name}});
  toml::table link{{"host", p.host},
                   {"lidar_port", p.ports.lidar},
                   {"position_port", p.ports.position},
                   {"nav_port", p.ports.nav},
                   {"stream_port", p.ports.stream},
                   {"command_port", p.ports.command}};
  if (!p.key_file.empty()) link.insert("key_file", p.key_file.string());
  root.insert("link", link);
  toml::table lidar{{"model", std::string(to_string(p.lidar_model))}, {"T_imu_lidar", pose_table(p.rig_imu.T_imu_lidar)}};
  if (!p.sensor_host.empty()) lidar.insert("sensor_address", p.sensor_host);
  root.insert("lidar", lidar);
  root.insert("navigation", toml::table{{"lever_arm_m", array_of(p.lever_arm_m)}});
  toml::array cameras;
  for (const CameraCalibration& c : p.rig_imu.cameras) {
    cameras.push_back(toml::table{{"name", c.name},
                                  {"width_px", c.width_px},
                                  {"height_px", c.height_px},
                                  {"fx_fy_cx_cy", toml::array{c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2)}},
                                  {"T_cam_lidar", pose_table(c.T_cam_lidar)}});
  }
  if (!cameras.empty()) root.insert("camera", cameras);
  std::ostringstream out;
  out << "# Terrascope robot profile (docs/robot-link.md)\n" << root << "\n";
  return out.str();
}

void write_robot_profile(const RobotProfile& profile, const std::filesystem::path& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << format_robot_profile(profile);
  out.close();
  if (!out) throw IoError(path.string() + ": cannot write the robot profile");
}

}  // namespace terrascope
