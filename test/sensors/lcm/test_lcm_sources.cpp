// LCM human and camera sources. Runs only inside tools/netns-run (a private network namespace
// with loopback multicast): CTest registers the binary through it.
#include <catch2/catch.hpp>

#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgproc.hpp>

#include "cahsor/bridge/camera/frame_source.hpp"
#include "cahsor/bridge/human/teleop_lcm.hpp"
#include "cahsor/image_t.hpp"
#include "cahsor/teleop_cmd_t.hpp"

using namespace cahsor;
using namespace cahsor::bridge;

namespace {
const std::string kUrl = "udpm://239.255.76.67:7667?ttl=0";
}

TEST_CASE("teleop lcm: off by default and says why") {
  human::TeleopLcmSource src(human::TeleopConfig{});
  CHECK_FALSE(src.good());
  CHECK(src.error().find("disabled") != std::string::npos);
  CHECK_FALSE(src.poll(0));
}

TEST_CASE("teleop lcm: round trip stamped at reception with clamping and reordering") {
  human::TeleopConfig cfg;
  cfg.enabled = true;
  cfg.lcm_url = kUrl;
  cfg.channel = "CAHSOR_TELEOP_TEST";
  ManualClock clock;
  human::TeleopLcmSource src(cfg, clock);
  REQUIRE(src.good());
  human::TeleopPublisher pub(kUrl);
  REQUIRE(pub.good());
  human::HumanCommand c;
  c.speed_mps = 1.2;
  c.steer_rad = -0.3;
  c.enabled = true;
  c.stamp = MonoTime{std::chrono::seconds(1)};
  REQUIRE(pub.publish(cfg.channel, c, "test-station"));
  clock.advance(std::chrono::milliseconds(7));
  std::optional<human::HumanCommand> got;
  for (int i = 0; i < 50 && !got; ++i)
    got = src.poll(20);
  REQUIRE(got);
  CHECK(got->source == human::HumanSource::kLcm);
  CHECK(got->speed_mps == Approx(1.2));
  CHECK(got->steer_rad == Approx(-0.3));
  CHECK(got->enabled);
  CHECK(got->stamp == clock.now());  // reception time, not the sender's
  // Raw messages: a gap, an out-of-range value, an old sequence number.
  lcm::LCM raw(kUrl);
  cahsor::teleop_cmd_t m;
  m.sender = "raw";
  m.seq = 5;  // publisher used seq 1: 3 missing
  m.speed_mps = 99.0;
  m.steering_rad = 0.1;
  m.enabled = true;
  raw.publish(cfg.channel, &m);
  got.reset();
  for (int i = 0; i < 50 && !got; ++i)
    got = src.poll(20);
  REQUIRE(got);
  CHECK(got->speed_mps == Approx(cfg.max_speed_mps));
  CHECK(src.counters().seq_gaps == 3);
  CHECK(src.counters().clamped == 1);
  m.seq = 4;
  raw.publish(cfg.channel, &m);
  for (int i = 0; i < 20 && src.counters().received < 3; ++i)
    CHECK_FALSE(src.poll(20));
  CHECK(src.counters().received == 3);
  CHECK(src.counters().seq_reordered == 1);
}

TEST_CASE("camera lcm: JPEG image_t round trip through the LCM image source") {
  camera::CameraConfig cfg;
  cfg.kind = camera::CameraSourceKind::kLcm;
  cfg.uri = kUrl;
  cfg.channel = "CAHSOR_CAMERA_TEST";
  ManualClock clock;
  camera::LcmImageSource src(cfg, clock);
  REQUIRE(src.good());
  camera::LcmImagePublisher pub(kUrl, cfg.channel, "front", 95);
  REQUIRE(pub.good());
  cv::Mat img(96, 128, CV_8UC3, cv::Scalar(10, 120, 200));
  cv::circle(img, {64, 48}, 20, cv::Scalar(255, 255, 255), -1);
  REQUIRE(pub.publish(img, MonoTime{std::chrono::milliseconds(1234)}));
  camera::CameraFrame f;
  camera::GrabStatus st = camera::GrabStatus::kTimeout;
  for (int i = 0; i < 50 && st != camera::GrabStatus::kFrame; ++i)
    st = src.grab(f, 20);
  REQUIRE(st == camera::GrabStatus::kFrame);
  CHECK(f.sender_t_ns == 1234000000);
  CHECK(f.stamp == clock.now());
  REQUIRE(f.image.size() == img.size());
  cv::Mat diff;
  cv::absdiff(f.image, img, diff);
  CHECK(cv::mean(diff)[0] < 4.0);
  // A corrupt payload is counted and named, and does not replace the last good frame.
  lcm::LCM raw(kUrl);
  cahsor::image_t bad;
  bad.encoding = cahsor::image_t::ENCODING_JPEG;
  bad.width = 128;
  bad.height = 96;
  bad.data.assign(64, 0x00);
  bad.size = 64;
  raw.publish(cfg.channel, &bad);
  for (int i = 0; i < 20 && src.counters().decode_errors == 0; ++i)
    src.grab(f, 20);
  CHECK(src.counters().decode_errors == 1);
  CHECK(src.last_error().find("64 bytes") != std::string::npos);
}
