#include "core/logs/kitti_calibration.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <iterator>

#include "core/base/error.hpp"
#include "core/base/text_parse.hpp"

namespace terrascope {
namespace {

Eigen::Isometry3d rigid_from(const KittiCalibFile& f, const std::string& r_key, const std::string& t_key) {
  const auto& r = f.get(r_key, 9);
  const auto& t = f.get(t_key, 3);
  Eigen::Matrix3d R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = nearest_rotation(R, f.path.string() + ":" + std::to_string(f.line_of.at(r_key)) + " " + r_key);
  T.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return T;
}

// K of a pinhole camera: upper triangular with a unit last row and positive focal lengths.
Eigen::Matrix3d pinhole_K(const Eigen::Matrix3d& K, const std::string& what) {
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0 || !(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) {
    throw CalibrationError(what + " is not the matrix of a pinhole camera");
  }
  return K;
}

std::string cam_suffix(int id) {
  std::string s = std::to_string(id);
  if (s.size() < 2) s.insert(s.begin(), '0');
  return s;
}

}  // namespace

KittiCalibFile KittiCalibFile::read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CalibrationError(path.string() + ": cannot open calibration file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw CalibrationError(path.string() + ": read error");
  return parse(text, path);
}

KittiCalibFile KittiCalibFile::parse(std::string_view text, const std::filesystem::path& path) {
  KittiCalibFile f;
  f.path = path;
  int line_no = 0;
  while (!text.empty()) {
    const auto nl = text.find('\n');
    const std::string_view l = trim(text.substr(0, nl));
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    ++line_no;
    if (l.empty()) continue;
    const auto colon = l.find(':');
    if (colon == std::string_view::npos || colon == 0) {
      throw CalibrationError(path.string() + ":" + std::to_string(line_no) + ": expected 'key: values'");
    }
    const std::string key(trim(l.substr(0, colon)));
    auto numbers = parse_doubles(l.substr(colon + 1));
    f.values[key] = numbers ? std::move(*numbers) : std::vector<double>{};
    f.line_of[key] = line_no;
  }
  return f;
}

const std::vector<double>& KittiCalibFile::get(const std::string& key, std::size_t count) const {
  const auto it = values.find(key);
  if (it == values.end()) throw CalibrationError(path.string() + ": key '" + key + "' is missing");
  const std::string where = path.string() + ":" + std::to_string(line_of.at(key)) + ": '" + key + "'";
  if (it->second.size() != count) {
    throw CalibrationError(where + " has " + std::to_string(it->second.size()) + " numbers, expected " +
                           std::to_string(count));
  }
  for (double v : it->second) {
    if (!std::isfinite(v)) throw CalibrationError(where + " has a non-finite value");
  }
  return it->second;
}

RigCalibration read_kitti_calibration(const std::filesystem::path& date_dir, std::span<const int> camera_ids) {
  const auto cam_to_cam = KittiCalibFile::read(date_dir / "calib_cam_to_cam.txt");
  const auto velo_to_cam = KittiCalibFile::read(date_dir / "calib_velo_to_cam.txt");
  const auto imu_to_velo = KittiCalibFile::read(date_dir / "calib_imu_to_velo.txt");

  RigCalibration rig;
  rig.T_imu_lidar = rigid_from(imu_to_velo, "R", "T").inverse();  // the file holds T_velo_imu
  const bool kitti_rectified = velo_to_cam.values.count("R") > 0;
  const Eigen::Isometry3d T_cam0_velo =
      kitti_rectified ? rigid_from(velo_to_cam, "R", "T") : Eigen::Isometry3d::Identity();
  auto T_rect0_cam0 = [&] {
    const auto& rr = cam_to_cam.get("R_rect_00", 9);
    Eigen::Matrix3d R_rect;
    R_rect << rr[0], rr[1], rr[2], rr[3], rr[4], rr[5], rr[6], rr[7], rr[8];
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = nearest_rotation(R_rect, cam_to_cam.path.string() + " R_rect_00");
    return T;
  };

  for (const int id : camera_ids) {
    const std::string sfx = cam_suffix(id);
    const bool rectified = cam_to_cam.values.count("P_rect_" + sfx) > 0;
    if (!rectified && cam_to_cam.values.count("K_" + sfx) == 0) {
      throw CalibrationError(cam_to_cam.path.string() + ": camera " + sfx + " has neither 'P_rect_" + sfx +
                             "' (KITTI, rectified) nor 'K_" + sfx + "' (per-camera form)");
    }
    const auto& size = cam_to_cam.get((rectified ? "S_rect_" : "S_") + sfx, 2);
    CameraCalibration cam;
    cam.name = "image_" + sfx;
    const std::optional<int> width = whole_int(size[0]), height = whole_int(size[1]);
    cam.width_px = width.value_or(0);
    cam.height_px = height.value_or(0);
    if (cam.width_px <= 0 || cam.height_px <= 0 || cam.width_px > 65535 || cam.height_px > 65535 ||
        long{cam.width_px} * cam.height_px > kMaxCameraPixels) {
      throw CalibrationError(cam_to_cam.path.string() + ": the size of camera " + sfx +
                             " is not a valid image size (at most 8192 × 8192 pixels)");
    }
    if (rectified) {
      // KITTI: rectified cameras sharing cam 0's rectification.
      const auto& p = cam_to_cam.get("P_rect_" + sfx, 12);
      Eigen::Matrix<double, 3, 4> P;
      P << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11];
      cam.K = pinhole_K(P.leftCols<3>(), cam_to_cam.path.string() + ": P_rect_" + sfx);
      Eigen::Isometry3d T_cam_rect0 = Eigen::Isometry3d::Identity();
      T_cam_rect0.translation() = cam.K.inverse() * P.col(3);
      cam.T_cam_lidar = T_cam_rect0 * T_rect0_cam0() * T_cam0_velo;
    } else {
      // Per-camera form (our recordings): K_0x, D_0x and the camera's own R_0x/T_0x from the
      // LiDAR in calib_velo_to_cam.txt; cameras facing different ways share no rectification.
      const auto& k = cam_to_cam.get("K_" + sfx, 9);
      Eigen::Matrix3d K;
      K << k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8];
      cam.K = pinhole_K(K, cam_to_cam.path.string() + ": K_" + sfx);
      for (const double d : cam_to_cam.get("D_" + sfx, 5)) {
        if (d != 0.0) {
          throw CalibrationError(cam_to_cam.path.string() + ": D_" + sfx +
                                 " has lens distortion; only rectified (distortion-free) images are supported");
        }
      }
      cam.T_cam_lidar = rigid_from(velo_to_cam, "R_" + sfx, "T_" + sfx);
    }
    rig.cameras.push_back(std::move(cam));
  }
  return rig;
}

void write_kitti_calibration(const std::filesystem::path& dir, const RigCalibration& rig) {
  auto numbers = [](const auto& m) {
    std::ostringstream os;
    os.precision(17);
    for (int r = 0; r < m.rows(); ++r) {
      for (int c = 0; c < m.cols(); ++c) os << (r == 0 && c == 0 ? "" : " ") << m(r, c);
    }
    return os.str();
  };
  auto write = [&](const char* name, const std::string& text) {
    const auto path = dir / name;
    std::ofstream out(path, std::ios::trunc);
    out << text;
    if (!out.flush()) throw IoError(path.string() + ": cannot write");
  };
  const Eigen::Isometry3d T_velo_imu = rig.T_imu_lidar.inverse();  // KITTI's imu_to_velo
  write("calib_imu_to_velo.txt", "R: " + numbers(T_velo_imu.linear()) + "\nT: " +
                                     numbers(T_velo_imu.translation().transpose()) + "\n");
  std::string velo_to_cam;
  std::string cam_to_cam;
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const CameraCalibration& cam = rig.cameras[i];
    const std::string sfx = cam_suffix(static_cast<int>(i));
    velo_to_cam += "R_" + sfx + ": " + numbers(cam.T_cam_lidar.linear()) + "\nT_" + sfx + ": " +
                   numbers(cam.T_cam_lidar.translation().transpose()) + "\n";
    cam_to_cam += "S_" + sfx + ": " + std::to_string(cam.width_px) + " " + std::to_string(cam.height_px) + "\nK_" + sfx +
                  ": " + numbers(cam.K) + "\nD_" + sfx + ": 0 0 0 0 0\n";
  }
  write("calib_velo_to_cam.txt", velo_to_cam);
  write("calib_cam_to_cam.txt", cam_to_cam);
}

}  // namespace terrascope
