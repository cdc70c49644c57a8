// Camera sources: a short MJPG AVI written with cv::VideoWriter and read back through the
// VideoCaptureSource (FFMPEG backend), JPEG/raw image payloads, and the calibration projection.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "cahsor/bridge/camera/frame_source.hpp"
#include "cahsor/bridge/camera/undistort.hpp"
#include "cahsor/image_t.hpp"

using namespace cahsor;
using namespace cahsor::bridge::camera;

namespace {

cv::Mat pattern(int i, int w = 160, int h = 120) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(20, 40, 60));
  cv::rectangle(img, cv::Rect(5 * i % (w - 20), 10, 20, 20), cv::Scalar(255, 255, 255), -1);
  return img;
}

std::string temp_path(const std::string& name) {
  auto dir =
      std::filesystem::temp_directory_path() / ("cahsor_camera_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

}  // namespace

TEST_CASE("camera: an MJPG AVI written with VideoWriter is read back frame by frame") {
  ::setenv("OPENCV_LOG_LEVEL", "ERROR", 0);
  const std::string path = temp_path("clip.avi");
  const int n = 12;
  {
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 15.0,
                      cv::Size(160, 120));
    REQUIRE(w.isOpened());
    for (int i = 0; i < n; ++i)
      w.write(pattern(i));
  }
  CameraConfig cfg;
  cfg.kind = CameraSourceKind::kFile;
  cfg.uri = path;
  ManualClock clock;
  VideoCaptureSource src(cfg, clock);
  CameraFrame f;
  int frames = 0;
  MonoTime last{};
  for (;;) {
    clock.advance(std::chrono::milliseconds(66));
    auto st = src.grab(f, 100);
    if (st == GrabStatus::kEndOfStream) break;
    REQUIRE(st == GrabStatus::kFrame);
    ++frames;
    CHECK(f.seq == static_cast<std::uint64_t>(frames));
    CHECK(f.stamp == clock.now());  // stamped at capture with the injected clock
    CHECK(f.stamp > last);
    last = f.stamp;
    REQUIRE(f.image.cols == 160);
    REQUIRE(f.image.rows == 120);
    CHECK(f.image.type() == CV_8UC3);
    // JPEG is lossy; the frame must still look like the pattern written.
    cv::Mat diff;
    cv::absdiff(f.image, pattern(frames - 1), diff);
    CHECK(cv::mean(diff)[0] < 8.0);
  }
  CHECK(frames == n);
  CHECK(src.counters().frames == static_cast<std::uint64_t>(n));
  // Looping: the clip restarts instead of ending.
  cfg.loop_file = true;
  VideoCaptureSource looping(cfg, clock);
  int got = 0;
  for (int i = 0; i < n + 5; ++i)
    got += looping.grab(f, 100) == GrabStatus::kFrame;
  CHECK(got == n + 5);
  std::filesystem::remove_all(std::filesystem::path(path).parent_path());
}

TEST_CASE("camera: a missing file or device reports lost with a reason and does not throw") {
  CameraConfig cfg;
  cfg.kind = CameraSourceKind::kFile;
  cfg.uri = "/nonexistent/clip.avi";
  VideoCaptureSource src(cfg);
  CameraFrame f;
  CHECK(src.grab(f, 10) == GrabStatus::kLost);
  CHECK(src.last_error().find("/nonexistent/clip.avi") != std::string::npos);
  cfg.kind = CameraSourceKind::kV4l2;
  cfg.uri = "/dev/video99";
  VideoCaptureSource dev(cfg);
  CHECK(dev.grab(f, 10) == GrabStatus::kLost);
  CHECK(dev.counters().failures == 1);
}

TEST_CASE("camera: image_t payloads, JPEG and raw, and their errors") {
  cv::Mat img = pattern(3);
  std::vector<std::uint8_t> jpeg;
  REQUIRE(encode_jpeg(img, 90, jpeg));
  CHECK(jpeg.size() > 100);
  CHECK(jpeg[0] == 0xFF);
  CHECK(jpeg[1] == 0xD8);
  cv::Mat out;
  std::string err;
  REQUIRE(decode_image(cahsor::image_t::ENCODING_JPEG, 160, 120, jpeg, out, &err));
  CHECK(out.size() == img.size());
  CHECK_FALSE(decode_image(cahsor::image_t::ENCODING_JPEG, 320, 240, jpeg, out, &err));
  CHECK(err.find("160x120") != std::string::npos);
  std::vector<std::uint8_t> junk(500, 0x42);
  CHECK_FALSE(decode_image(cahsor::image_t::ENCODING_JPEG, 0, 0, junk, out, &err));
  CHECK(err.find("500 bytes") != std::string::npos);
  std::vector<std::uint8_t> raw(img.data, img.data + img.total() * 3);
  REQUIRE(decode_image(cahsor::image_t::ENCODING_RAW_BGR8, 160, 120, raw, out, &err));
  CHECK(cv::norm(out, img, cv::NORM_INF) == 0.0);
  CHECK_FALSE(decode_image(cahsor::image_t::ENCODING_RAW_BGR8, 161, 120, raw, out, &err));
  CHECK_FALSE(decode_image(99, 160, 120, raw, out, &err));
}

TEST_CASE("camera: calibration projection through intrinsics, distortion and extrinsics") {
  CameraCalibration c;
  c.intrinsics = {640, 480, 500.0, 500.0, 320.0, 240.0};
  c.extrinsics.t_vc_m = {0.3, 0.0, 0.5};  // 0.3 m ahead of the rear axle, 0.5 m up
  // Default rotation: optical axis along vehicle +x.
  cv::Point2d px;
  REQUIRE(project_vehicle_point(c, {10.3, 0.0, 0.5}, px));
  CHECK(px.x == Approx(320.0));
  CHECK(px.y == Approx(240.0));
  REQUIRE(project_vehicle_point(c, {10.3, 1.0, 0.5}, px));  // 1 m to the left: image left
  CHECK(px.x == Approx(320.0 - 50.0));
  REQUIRE(project_vehicle_point(c, {10.3, 0.0, 0.0}, px));  // on the ground: below centre
  CHECK(px.y == Approx(240.0 + 25.0));
  CHECK_FALSE(project_vehicle_point(c, {-5.0, 0.0, 0.5}, px));  // behind the camera
  c.distortion.coeffs = {-0.2, 0.0, 0.0, 0.0, 0.0};
  REQUIRE(project_vehicle_point(c, {10.3, 5.0, 0.5}, px));
  const double x = -0.5, r2 = x * x;
  CHECK(px.x == Approx(320.0 + 500.0 * x * (1 - 0.2 * r2)));
  auto k = camera_matrix(c.intrinsics);
  CHECK(k(0, 0) == 500.0);
  CHECK(k(1, 2) == 240.0);
  CHECK(distortion_vector(c.distortion).at<double>(0, 0) == -0.2);
}

namespace {
void put_be32(std::vector<std::uint8_t>& b, std::size_t at, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i)
    b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(u >> (24 - 8 * i));
}
}  // namespace

// Found by fuzzing (tools/cmake/lcm_harden.cmake): LCM's generated decoder threw std::length_error
// on a string or array length field below 1 (inside an LCM callback, that ends the process), read
// 2 GiB past the datagram for a string length of INT32_MIN, and resized the data to the size field
// before checking that so many bytes followed.
TEST_CASE("camera: an image_t whose length fields lie is refused, never thrown") {
  cahsor::image_t m;
  m.t_ns = 1;
  m.seq = 2;
  m.frame_id = "front";
  m.width = 2;
  m.height = 1;
  m.encoding = cahsor::image_t::ENCODING_RAW_BGR8;
  m.data = {1, 2, 3, 4, 5, 6};
  m.size = 6;
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  REQUIRE(m.encode(buf.data(), 0, static_cast<int>(buf.size())) == static_cast<int>(buf.size()));
  auto decodes = [](const std::vector<std::uint8_t>& b, std::size_t n, cahsor::image_t& out) {
    return out.decode(b.data(), 0, static_cast<int>(n)) >= 0;  // must not throw
  };
  cahsor::image_t out;
  REQUIRE(decodes(buf, buf.size(), out));
  CHECK(out.frame_id == "front");
  CHECK(out.data == m.data);

  constexpr std::size_t kIdLen = 24, kSize = 24 + 4 + 6 + 9;  // "front" and its NUL: 6 bytes
  for (std::int32_t lie : {0, -1, INT32_MIN}) {
    INFO("frame_id length " << lie);
    auto b = buf;
    put_be32(b, kIdLen, lie);
    CHECK_FALSE(decodes(b, b.size(), out));
  }
  for (std::int32_t lie : {-1, INT32_MIN, 7, INT32_MAX}) {
    INFO("data size " << lie);
    auto b = buf;
    put_be32(b, kSize, lie);
    CHECK_FALSE(decodes(b, b.size(), out));
  }
  for (std::size_t n = 0; n < buf.size(); ++n)
    CHECK_FALSE(decodes(buf, n, out));
}
