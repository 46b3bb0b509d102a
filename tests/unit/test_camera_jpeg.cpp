// A camera frame's JPEG is read before it is decoded (core/link/camera_jpeg.hpp): its frame
// header against OpenCV's own encoder, a frame of the camera's size decoding, and everything
// else — a forged size, another size, not a JPEG, cut short — refused by name, the forged size
// without the memory it claims.
#include <gtest/gtest.h>

#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "core/link/camera_jpeg.hpp"
#include "core/link/robot_profile.hpp"
#include "tests/support/memory_cap.hpp"

namespace terrascope {
namespace {

std::vector<std::byte> encode(const cv::Mat& image, const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(".jpg", image, bytes, params));
  std::vector<std::byte> out(bytes.size());
  std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

CameraCalibration camera(int width, int height) {
  CameraCalibration c;
  c.name = "front";
  c.width_px = width;
  c.height_px = height;
  return c;
}

// Where the frame header's height is (two bytes, then the width): found by its marker, which
// OpenCV's encoder writes once (SOF0 for baseline).
std::size_t sof_height_at(const std::vector<std::byte>& jpeg) {
  for (std::size_t i = 0; i + 1 < jpeg.size(); ++i) {
    if (jpeg[i] == std::byte{0xFF} && jpeg[i + 1] == std::byte{0xC0}) return i + 5;
  }
  ADD_FAILURE() << "no SOF0 marker";
  return 0;
}

TEST(CameraJpeg, TheHeaderGivesTheSizeOpenCvEncoded) {
  struct Case {
    int width, height, type;
    bool progressive;
  };
  for (const Case c : {Case{64, 48, CV_8UC3, false}, Case{659, 493, CV_8UC3, false}, Case{1, 1, CV_8UC1, false},
                       Case{4000, 3, CV_8UC3, true}, Case{17, 2900, CV_8UC1, true}}) {
    const std::vector<std::byte> jpeg = encode(cv::Mat(c.height, c.width, c.type, cv::Scalar::all(90)),
                                               {cv::IMWRITE_JPEG_PROGRESSIVE, c.progressive ? 1 : 0});
    std::string why;
    const std::optional<ImageHeader> h = read_jpeg_header(jpeg, why);
    ASSERT_TRUE(h) << c.width << "×" << c.height << ": " << why;
    EXPECT_EQ(h->width_px, c.width);
    EXPECT_EQ(h->height_px, c.height);
    EXPECT_EQ(h->components, c.type == CV_8UC3 ? 3 : 1);
    EXPECT_EQ(h->precision_bits, 8);
  }
}

TEST(CameraJpeg, AFrameOfTheCamerasSizeDecodes) {
  const std::vector<std::byte> jpeg = encode(cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 128, 255)));
  Diagnostics diag;
  const cv::Mat bgr = decode_camera_jpeg(jpeg, camera(64, 48), diag, "test");
  ASSERT_EQ(bgr.cols, 64);
  ASSERT_EQ(bgr.rows, 48);
  const cv::Vec3b px = bgr.at<cv::Vec3b>(20, 30);
  EXPECT_NEAR(px[0], 0, 8);
  EXPECT_NEAR(px[1], 128, 8);
  EXPECT_NEAR(px[2], 255, 8);
  EXPECT_EQ(diag.total(), 0U);
}

// A 64 × 48 frame whose header claims 32767 × 32767: OpenCV would allocate 3 GiB for it (under
// its own limit of 2^30 pixels) and fill it. It is refused from the header, in a child whose
// address space is capped at 512 MB more.
TEST(CameraJpeg, AForgedSizeIsRefusedBeforeOpenCvAllocatesIt) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves more address space than the cap allows";
#endif
  std::vector<std::byte> jpeg = encode(cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30)));
  const std::size_t at = sof_height_at(jpeg);
  for (std::size_t k = 0; k < 4; k += 2) {
    jpeg[at + k] = std::byte{0x7F};
    jpeg[at + k + 1] = std::byte{0xFF};
  }
  std::string why;
  const std::optional<ImageHeader> h = read_jpeg_header(jpeg, why);
  ASSERT_TRUE(h) << why;
  EXPECT_EQ(h->width_px, 32767);
  EXPECT_EQ(h->height_px, 32767);
  const int rc = with_memory_cap([&] {
    Diagnostics diag;
    const cv::Mat bgr = decode_camera_jpeg(jpeg, camera(64, 48), diag, "robot 10.0.0.2:8311");
    if (!bgr.empty()) return 1;
    if (diag.count(WarningKind::kUnusableImage) != 1) return 2;
    const std::string& m = diag.messages().at(0);
    const bool named = m.find("robot 10.0.0.2:8311") != std::string::npos && m.find("front") != std::string::npos &&
                       m.find("64 × 48 px") != std::string::npos && m.find("it is 32767 × 32767 px") != std::string::npos;
    return named ? 0 : 3;
  });
  EXPECT_EQ(rc, 0);
}

TEST(CameraJpeg, WhatIsNotAJpegOfTheCamerasSizeIsRefusedByName) {
  const cv::Mat image(48, 64, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<std::uint8_t> png_bytes;
  ASSERT_TRUE(cv::imencode(".png", image, png_bytes));
  std::vector<std::byte> png(png_bytes.size());
  std::memcpy(png.data(), png_bytes.data(), png.size());
  const std::vector<std::byte> jpeg = encode(image);
  const std::vector<std::byte> cut(jpeg.begin(), jpeg.begin() + 30);
  const std::vector<std::byte> wider = encode(cv::Mat(48, 65, CV_8UC3, cv::Scalar(1, 2, 3)));
  std::vector<std::byte> no_frame_header = jpeg;  // SOF0 renamed to a comment (COM, 0xFE)
  no_frame_header[sof_height_at(jpeg) - 4] = std::byte{0xFE};
  const std::vector<std::pair<std::vector<std::byte>, std::string>> cases = {
      {png, "not a JPEG"},
      {{}, "not a JPEG"},
      {cut, "runs past the end"},
      {wider, "it is 65 × 48 px"},
      {no_frame_header, "a scan comes before the frame header"},
  };
  for (const auto& [bytes, words] : cases) {
    Diagnostics diag;
    EXPECT_TRUE(decode_camera_jpeg(bytes, camera(64, 48), diag, "test").empty()) << words;
    ASSERT_EQ(diag.count(WarningKind::kUnusableImage), 1U) << words;
    EXPECT_NE(diag.messages().at(0).find(words), std::string::npos) << diag.messages().at(0);
  }
}

// A profile cannot ask for a camera larger than 8192 × 8192, so no frame decodes to more.
TEST(CameraJpeg, AProfilesCameraIsAtMost8192By8192) {
  RobotProfile p;
  p.rig_imu.cameras.push_back(camera(8192, 8192));
  p.rig_imu.cameras[0].K(0, 0) = p.rig_imu.cameras[0].K(1, 1) = 500.0;
  EXPECT_EQ(parse_robot_profile(format_robot_profile(p), "ok.toml").rig_imu.cameras.at(0).width_px, 8192);
  p.rig_imu.cameras[0].height_px = 8193;
  try {
    (void)parse_robot_profile(format_robot_profile(p), "big.toml");
    FAIL() << "a 8192 × 8193 camera was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("more than 67108864 pixels"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace terrascope
