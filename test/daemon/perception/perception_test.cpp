// Perception's deterministic part: the calibration's pose, and patches cut from synthetic frames
// whose ground footprints are painted through the same projection (flat ground, no distortion:
// a rectangle on the ground is a convex quadrilateral in the image).
#include <catch2/catch.hpp>

#include <array>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "cahsor/bridge/camera/undistort.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/triple_buffer.hpp"
#include "sim_camera.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using cahsor::daemon::test::sim_camera;

namespace {

cv::Point project(const CameraCalibrationConfig& c, double x, double y) {
  cv::Point2d p;
  REQUIRE(bridge::camera::project_vehicle_point(to_calibration(c), {x, y, 0.0}, p));
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

// Paints the ground rectangle [x0, x1] x [y0, y1] in `bgr`.
void paint(cv::Mat& img, const CameraCalibrationConfig& c, double x0, double x1, double y0,
           double y1, const cv::Scalar& bgr) {
  const std::array<cv::Point, 4> q = {project(c, x0, y0), project(c, x1, y0), project(c, x1, y1),
                                      project(c, x0, y1)};
  cv::fillConvexPoly(img, q.data(), 4, bgr);
}

// Channel ch (0 R, 1 G, 2 B) of patch pixel (v, u).
float at(const float* patch, int ch, int v, int u) {
  return patch[ch * kPatchSide * kPatchSide + v * kPatchSide + u];
}

}  // namespace

TEST_CASE("camera calibration: the optical axis meets the ground at the principal point") {
  const CameraCalibrationConfig c = sim_camera();
  const double ahead = c.z_m / std::tan(c.pitch_deg * 3.14159265358979323846 / 180.0);
  cv::Point2d p;
  REQUIRE(bridge::camera::project_vehicle_point(to_calibration(c), {c.x_m + ahead, 0.0, 0.0}, p));
  CHECK(p.x == Approx(c.cx).margin(1e-9));
  CHECK(p.y == Approx(c.cy).margin(1e-9));
  // Left of the centre line is left in the image, farther is higher.
  REQUIRE(bridge::camera::project_vehicle_point(to_calibration(c), {2.0, 0.5, 0.0}, p));
  CHECK(p.x < c.cx);
  cv::Point2d far;
  REQUIRE(bridge::camera::project_vehicle_point(to_calibration(c), {4.0, 0.5, 0.0}, far));
  CHECK(far.y < p.y);
  // Behind the camera: not projected.
  CHECK_FALSE(bridge::camera::project_vehicle_point(to_calibration(c), {c.x_m - 1.0, 0.0, 0.0}, p));
}

TEST_CASE("patch extractor cuts bird's-eye patches, CHW RGB in [0,1], without allocating") {
  const CameraCalibrationConfig c = sim_camera();
  PerceptionConfig pc;  // 15 x 51, vehicle patch 1.5 m ahead, footprint 1.0 x 0.66 m
  PatchExtractor ex(c, pc);
  REQUIRE(ex.patches() == 15 * 51 + 1);
  PatchSet out;
  ex.init(out);
  REQUIRE(out.grid.size() == std::size_t{15 * 51} * kPatchFloats);

  // The shared-control footprint: far-left quarter green, the rest red; the scene elsewhere blue.
  cv::Mat img(ex.image_size(), CV_8UC3, cv::Scalar(255, 0, 0));
  const double x = pc.vehicle_patch_ahead_m, L = pc.patch_length_m, W = pc.patch_width_m;
  paint(img, c, x - L / 2, x + L / 2, -W / 2, W / 2, cv::Scalar(0, 0, 255));
  paint(img, c, x, x + L / 2, 0.0, W / 2, cv::Scalar(0, 255, 0));

  ex.extract(img, out);
  const float* v = out.vehicle.data();
  CHECK(out.vehicle_visible == 1.0f);
  // Row 0 = far edge, column 0 = left edge; R is channel 0 (the frame is BGR).
  CHECK(at(v, 1, 10, 10) == Approx(1.0f));  // far-left: green
  CHECK(at(v, 0, 10, 10) == Approx(0.0f));
  CHECK(at(v, 0, 50, 50) == Approx(1.0f));  // near-right: red
  CHECK(at(v, 1, 50, 50) == Approx(0.0f));
  CHECK(at(v, 2, 50, 50) == Approx(0.0f));
  CHECK(at(v, 0, 10, 50) == Approx(1.0f));  // far-right: red
  CHECK(at(v, 0, 50, 10) == Approx(1.0f));  // near-left: red
  // Grid patch (row 0, centre column) is the same footprint: the same pixels.
  REQUIRE(ex.centre_x(0) == Approx(x));
  REQUIRE(ex.centre_y(25) == Approx(0.0));
  const float* g = out.grid.data() + std::size_t{25} * kPatchFloats;
  CHECK(std::equal(v, v + kPatchFloats, g));
  // Row 4, column 15 is 2.5 m ahead, 1 m to the left: blue ground, none of the footprint's red.
  REQUIRE(ex.centre_x(4) == Approx(2.5));
  REQUIRE(ex.centre_y(15) == Approx(1.0));
  const std::size_t left_i = 4 * 51 + 15;
  CHECK(out.grid_visible[left_i] == 1.0f);
  const float* left = out.grid.data() + left_i * kPatchFloats;
  CHECK(at(left, 2, 32, 32) == Approx(1.0f));
  CHECK(at(left, 0, 32, 32) == Approx(0.0f));
  // Column 0 (2.5 m left) at the nearest row is mostly outside the 90-degree view.
  CHECK(out.grid_visible[0] < 0.5f);
  for (float f : out.grid)
    REQUIRE((f >= 0.0f && f <= 1.0f));

  // Every further frame: no allocation in the extraction.
  const std::uint64_t before = thread_allocations();
  for (int i = 0; i < 5; ++i)
    ex.extract(img, out);
  CHECK(thread_allocations() - before == 0);
}

TEST_CASE("patch extractor: a footprint the camera cannot see is black and reported invisible") {
  const CameraCalibrationConfig c = sim_camera();
  PerceptionConfig pc;
  pc.grid_rows = 2;
  pc.grid_cols = 3;
  pc.vehicle_patch_ahead_m = 0.0;  // under the rear axle: behind the camera
  PatchExtractor ex(c, pc);
  PatchSet out;
  ex.init(out);
  cv::Mat img(ex.image_size(), CV_8UC3, cv::Scalar(255, 255, 255));
  ex.extract(img, out);
  CHECK(out.vehicle_visible == 0.0f);
  for (float f : out.vehicle)
    REQUIRE(f == 0.0f);
  for (float f : out.grid_visible)
    CHECK(f == 1.0f);  // 1.5 m and 1.75 m ahead, +-0.1 m: in view
  CHECK(out.grid[0] == Approx(1.0f));
}

TEST_CASE("triple buffer hands over the newest value and counts the ones replaced") {
  TripleBuffer<std::vector<int>> tb;
  tb.init([](std::vector<int>& v) { v.assign(4, 0); });
  CHECK_FALSE(tb.take());
  tb.back()[0] = 1;
  tb.publish();
  REQUIRE(tb.take());
  CHECK(tb.front()[0] == 1);
  CHECK_FALSE(tb.take());  // nothing newer
  CHECK(tb.front()[0] == 1);
  tb.back()[0] = 2;
  tb.publish();
  tb.back()[0] = 3;
  tb.publish();  // 2 replaced before it was taken
  REQUIRE(tb.take());
  CHECK(tb.front()[0] == 3);
  CHECK(tb.published() == 3);
  CHECK(tb.overwritten() == 1);
  // The writer never writes the slot the reader holds.
  for (int i = 4; i < 100; ++i) {
    tb.back()[0] = i;
    CHECK(&tb.back() != &tb.front());
    tb.publish();
    if (i % 3 == 0) {
      REQUIRE(tb.take());
      CHECK(tb.front()[0] == i);
    }
  }
}
