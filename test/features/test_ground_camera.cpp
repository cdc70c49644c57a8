// The shared feature code (models/features): the attitude-aware ground camera and patch maps.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "cahsor/bridge/camera/undistort.hpp"
#include "cahsor/features/ground_camera.hpp"
#include "cahsor/features/patch.hpp"

using namespace cahsor;
using cahsor::features::Attitude;
using cahsor::features::Footprint;
using cahsor::features::GroundCamera;
using cahsor::features::PatchMap;

namespace {

constexpr double kPi = 3.14159265358979323846;

// hunter-sim's camera (config/sim/sensors.yaml), with some distortion so it is exercised.
bridge::camera::CameraCalibration sim_calibration(bool distorted) {
  bridge::camera::CameraCalibration c;
  c.intrinsics = {160, 120, 80.0, 80.0, 79.5, 59.5};
  if (distorted) c.distortion.coeffs = {-0.12, 0.03, 0.001, -0.0005, 0.0};
  c.extrinsics.t_vc_m = {0.625, 0.0, 0.58};
  const Eigen::Quaterniond q0(0.5, -0.5, 0.5, -0.5);  // optical frame looking forward
  const Eigen::Quaterniond qp(Eigen::AngleAxisd(30.0 * kPi / 180.0, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond q = qp * q0;
  c.extrinsics.q_vc_wxyz = {q.w(), q.x(), q.y(), q.z()};
  return c;
}

// The same camera with the body attitude folded into its mounting: R_LB (t, R_vc).
bridge::camera::CameraCalibration tilted(bridge::camera::CameraCalibration c, const Attitude& a) {
  const Eigen::Matrix3d r_lb = (Eigen::AngleAxisd(a.pitch_rad, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(a.roll_rad, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  const Eigen::Vector3d t = r_lb * Eigen::Vector3d(c.extrinsics.t_vc_m.data());
  const auto& w = c.extrinsics.q_vc_wxyz;
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(r_lb) * Eigen::Quaterniond(w[0], w[1], w[2], w[3]);
  c.extrinsics.t_vc_m = {t.x(), t.y(), t.z()};
  c.extrinsics.q_vc_wxyz = {q.w(), q.x(), q.y(), q.z()};
  return c;
}

}  // namespace

TEST_CASE("ground camera: level body is the calibration's flat-ground projection") {
  const auto cal = sim_calibration(true);
  const GroundCamera cam(cal);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0.8, 6.0), uy(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const double x = ux(rng), y = uy(rng);
    cv::Point2d a, b;
    const bool fa = cam.project({x, y, 0.0}, Attitude{}, a);
    const bool fb = bridge::camera::project_vehicle_point(cal, {x, y, 0.0}, b);
    REQUIRE(fa == fb);
    CHECK(a.x == Approx(b.x).margin(1e-9));
    CHECK(a.y == Approx(b.y).margin(1e-9));
  }
}

TEST_CASE("ground camera: the body attitude turns the mounting about the origin") {
  const auto cal = sim_calibration(true);
  const GroundCamera cam(cal);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(0.8, 6.0), uy(-3.0, 3.0), ua(-0.25, 0.25);
  for (int i = 0; i < 50; ++i) {
    const Attitude att{ua(rng), ua(rng)};
    const GroundCamera folded(tilted(cal, att));
    for (int k = 0; k < 20; ++k) {
      const double x = ux(rng), y = uy(rng);
      cv::Point2d a, b;
      const bool fa = cam.project({x, y, 0.0}, att, a);
      const bool fb = folded.project({x, y, 0.0}, Attitude{}, b);
      REQUIRE(fa == fb);
      if (!fa) continue;
      CHECK(a.x == Approx(b.x).margin(1e-7));
      CHECK(a.y == Approx(b.y).margin(1e-7));
    }
  }
}

TEST_CASE("ground camera: nose down shows the ground higher, left side up shifts it sideways") {
  const GroundCamera cam(sim_calibration(false));
  cv::Point2d level, down, rolled;
  REQUIRE(cam.project({2.0, 0.0, 0.0}, Attitude{}, level));
  REQUIRE(cam.project({2.0, 0.0, 0.0}, Attitude{0.0, 0.05}, down));
  CHECK(down.y < level.y - 2.0);  // looking further down: the same point moves up the image
  CHECK(down.x == Approx(level.x).margin(1e-9));
  // Left side up (roll +): the roll axis is x, so the centre line stays; the ground on the left
  // is now below the body's plane (lower in the image), the ground on the right above it.
  cv::Point2d left, left_rolled, right, right_rolled;
  REQUIRE(cam.project({2.0, 0.0, 0.0}, Attitude{0.05, 0.0}, rolled));
  CHECK(rolled.x == Approx(level.x).margin(1e-9));
  CHECK(rolled.y == Approx(level.y).margin(1e-9));
  REQUIRE(cam.project({2.0, 0.8, 0.0}, Attitude{}, left));
  REQUIRE(cam.project({2.0, 0.8, 0.0}, Attitude{0.05, 0.0}, left_rolled));
  REQUIRE(cam.project({2.0, -0.8, 0.0}, Attitude{}, right));
  REQUIRE(cam.project({2.0, -0.8, 0.0}, Attitude{0.05, 0.0}, right_rolled));
  CHECK(left_rolled.y > left.y + 0.5);
  CHECK(right_rolled.y < right.y - 0.5);
}

TEST_CASE("patch map: a turned footprint, visibility and the byte cut") {
  const GroundCamera cam(sim_calibration(false));
  // Column 0 of a footprint turned 90 degrees left is its left edge: behind (-x) in the level
  // frame; row 0 its far edge: left (+y).
  Footprint f{2.0, 0.0, kPi / 2, 1.0, 0.5};
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  features::footprint_point(f, 0, 0, x0, y0);
  features::footprint_point(f, 63, 63, x1, y1);
  CHECK(y0 > 0.45);
  CHECK(x0 < 2.0 - 0.2);
  CHECK(y1 < -0.45);
  CHECK(x1 > 2.0 + 0.2);

  PatchMap m;
  REQUIRE(m.build(cam, Attitude{}, f) == 1.0f);
  CHECK(PatchMap::estimate_visible(cam, Attitude{}, f, 8) == 1.0f);
  // A footprint half outside the 90-degree view (its centre on the left edge of the view).
  Footprint side{2.0, 2.0 - 0.625 + 0.0, 0.0, 1.0, 1.0};
  const float v = m.build(cam, Attitude{}, side);
  CHECK(v > 0.3f);
  CHECK(v < 0.7f);
  CHECK(PatchMap::estimate_visible(cam, Attitude{}, side, 4) == Approx(v).margin(0.1));

  cv::Mat img(cam.image_size(), CV_8UC3);
  cv::randu(img, 0, 256);
  std::vector<float> fl(features::kPatchFloats);
  std::vector<std::uint8_t> by(features::kPatchFloats);
  m.cut(img, fl.data());
  m.cut(img, by.data());
  int black = 0;
  for (int i = 0; i < features::kPatchFloats; ++i) {
    REQUIRE(std::abs(fl[static_cast<std::size_t>(i)] * 255.0f - by[static_cast<std::size_t>(i)]) <=
            0.5f + 1e-3f);
    black += by[static_cast<std::size_t>(i)] == 0 && fl[static_cast<std::size_t>(i)] == 0.0f;
  }
  CHECK(black >= static_cast<int>((1.0f - v) * features::kPatchFloats) - 3);
}
