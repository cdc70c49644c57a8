// LCM human and camera sources. Runs only inside tools/netns-run (a private network namespace
// with loopback multicast): CTest registers the binary through it.
#include <catch2/catch.hpp>

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "cahsor/auth_epoch_t.hpp"
#include "cahsor/bridge/auth/message_auth.hpp"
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

namespace {
auth::Key key_of(std::uint8_t b) {
  auth::Key k;
  k.bytes.fill(b);
  return k;
}

// The daemon's side of the epoch: auth_epoch_t on CAHSOR_AUTH.
void publish_epoch(std::int64_t epoch) {
  lcm::LCM l(kUrl);
  cahsor::auth_epoch_t e;
  e.t_ns = 1;
  e.epoch = epoch;
  l.publish(auth::kEpochChannel, &e);
}

// Captures every raw message on a channel (to replay it).
struct Tap {
  lcm::LCM l{kUrl};
  std::vector<std::vector<std::uint8_t>> got;
  explicit Tap(const std::string& channel) {
    lcm_subscribe(l.getUnderlyingLCM(), channel.c_str(), &Tap::on, this);
  }
  static void on(const lcm_recv_buf_t* b, const char*, void* self) {
    const auto* p = static_cast<const std::uint8_t*>(b->data);
    static_cast<Tap*>(self)->got.emplace_back(p, p + b->data_size);
  }
  void pump() {
    for (int i = 0; i < 10; ++i)
      l.handleTimeout(10);
  }
};

struct TeleopRig {
  human::TeleopConfig cfg;
  ManualClock clock;
  std::unique_ptr<human::TeleopLcmSource> src;
  explicit TeleopRig(std::int64_t epoch = 1234) {
    cfg.enabled = true;
    cfg.lcm_url = kUrl;
    cfg.channel = "CAHSOR_TELEOP_TEST";
    cfg.key = key_of(7);
    cfg.epoch = epoch;
    src = std::make_unique<human::TeleopLcmSource>(cfg, clock);
  }
  std::optional<human::HumanCommand> next(int tries = 25) {
    std::optional<human::HumanCommand> got;
    for (int i = 0; i < tries && !got; ++i)
      got = src->poll(20);
    return got;
  }
};

human::HumanCommand cmd(double v) {
  human::HumanCommand c;
  c.speed_mps = v;
  c.steer_rad = -0.3;
  c.enabled = true;
  c.stamp = MonoTime{std::chrono::seconds(1)};
  return c;
}

// A publisher that learnt the epoch (it listens on CAHSOR_AUTH while the epoch is published).
std::unique_ptr<human::TeleopPublisher> publisher(const auth::Key& k, std::int64_t epoch,
                                                  const std::string& channel) {
  auto pub = std::make_unique<human::TeleopPublisher>(kUrl, k, channel);
  for (int i = 0; i < 20 && !pub->wait_for_epoch(20); ++i)
    publish_epoch(epoch);
  return pub;
}
}  // namespace

TEST_CASE("teleop lcm: an authenticated command round trip, stamped at reception, clamped") {
  TeleopRig r;
  REQUIRE(r.src->good());
  auto pub = publisher(r.cfg.key, r.cfg.epoch, r.cfg.channel);
  REQUIRE(pub->wait_for_epoch(0));
  REQUIRE(pub->publish(cmd(1.2), "test-station"));
  r.clock.advance(std::chrono::milliseconds(7));
  auto got = r.next();
  REQUIRE(got);
  CHECK(got->source == human::HumanSource::kLcm);
  CHECK(got->speed_mps == Approx(1.2));
  CHECK(got->steer_rad == Approx(-0.3));
  CHECK(got->enabled);
  CHECK(got->stamp == r.clock.now());  // reception time, not the sender's
  REQUIRE(pub->publish(cmd(99.0), "test-station"));
  got = r.next();
  REQUIRE(got);
  CHECK(got->speed_mps == Approx(r.cfg.max_speed_mps));
  CHECK(r.src->counters().clamped == 1);
  CHECK(r.src->auth_counters().accepted == 2);
}

TEST_CASE("Defect 6/13: teleop refuses a wrong key, a replay, another epoch; a restart is fine") {
  TeleopRig r;
  REQUIRE(r.src->good());
  Tap tap(r.cfg.channel);
  // Another key: a bad MAC, whatever the counter says (a forged huge counter cannot lock out).
  auto forger = publisher(key_of(8), r.cfg.epoch, r.cfg.channel);
  REQUIRE(forger->publish(cmd(1.0), "forger"));
  CHECK_FALSE(r.next(10));
  CHECK(r.src->auth_counters().bad_mac == 1);
  // The right key but a message made for another run of the daemon.
  auto stale = publisher(r.cfg.key, r.cfg.epoch + 1, r.cfg.channel);
  REQUIRE(stale->publish(cmd(1.0), "old-run"));
  CHECK_FALSE(r.next(10));
  CHECK(r.src->auth_counters().wrong_epoch == 1);
  // The operator: accepted; the same bytes again (a replay): refused.
  auto op = publisher(r.cfg.key, r.cfg.epoch, r.cfg.channel);
  REQUIRE(op->publish(cmd(0.5), "operator"));
  REQUIRE(r.next());
  tap.pump();
  REQUIRE_FALSE(tap.got.empty());
  const std::vector<std::uint8_t> captured = tap.got.back();
  lcm::LCM raw(kUrl);
  raw.publish(r.cfg.channel, captured.data(), static_cast<unsigned>(captured.size()));
  CHECK_FALSE(r.next(10));
  CHECK(r.src->auth_counters().replayed == 1);
  // A tampered byte: bad MAC.
  std::vector<std::uint8_t> tampered = captured;
  tampered[20] ^= 0x01;
  raw.publish(r.cfg.channel, tampered.data(), static_cast<unsigned>(tampered.size()));
  CHECK_FALSE(r.next(10));
  CHECK(r.src->auth_counters().bad_mac == 2);
  // The operator station restarts: a new session, accepted at once (nobody locked out).
  auto restarted = publisher(r.cfg.key, r.cfg.epoch, r.cfg.channel);
  REQUIRE(restarted->publish(cmd(0.7), "operator"));
  auto got = r.next();
  REQUIRE(got);
  CHECK(got->speed_mps == Approx(0.7));
  // The old session is retired: its next (genuine, never seen) message is refused.
  REQUIRE(op->publish(cmd(0.9), "operator"));
  CHECK_FALSE(r.next(10));
  CHECK(r.src->auth_counters().retired_session == 1);
  CHECK(r.src->auth_counters().accepted == 2);
}

TEST_CASE("Defect 13: a teleop source without LCM sleeps its timeout instead of spinning") {
  human::TeleopConfig cfg;
  cfg.enabled = true;
  cfg.lcm_url = "udpm://300.0.0.1:7667";  // cannot be opened
  human::TeleopLcmSource src(cfg);
  REQUIRE_FALSE(src.good());
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_FALSE(src.poll(30));
  CHECK(std::chrono::steady_clock::now() - t0 >= std::chrono::milliseconds(30));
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
