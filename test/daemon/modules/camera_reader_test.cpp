// The camera module (CameraReader::step) on a scripted frame source and a ManualClock: frames into
// the frame cell at the calibration's size, camera_t_ns, the JPEG pass of a video camera's frames,
// the camera.record_hz republishing of those bytes, and no spinning on a lost source.
#include <catch2/catch.hpp>

#include <chrono>
#include <deque>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "cahsor/daemon/camera_reader.hpp"
#include "manual_pacer.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace camera = cahsor::bridge::camera;

namespace {

struct ScriptedSource final : camera::FrameSource {
  std::deque<std::pair<camera::GrabStatus, camera::CameraFrame>> script;
  camera::SourceCounters counters_{};
  std::string error_;
  camera::GrabStatus grab(camera::CameraFrame& out, int) override {
    if (script.empty()) return camera::GrabStatus::kTimeout;
    auto [st, f] = script.front();
    script.pop_front();
    if (st == camera::GrabStatus::kFrame) out = f;
    return st;
  }
  const camera::SourceCounters& counters() const override { return counters_; }
  const std::string& last_error() const override { return error_; }
  void frame(MonoTime t, std::uint64_t seq, cv::Mat img) {
    camera::CameraFrame f;
    f.stamp = t;
    f.seq = seq;
    f.sender_t_ns = to_ns(t) - 1000;
    f.image = std::move(img);
    script.emplace_back(camera::GrabStatus::kFrame, f);
  }
};

struct Recorded final : FrameRecorder {
  std::vector<MonoTime> at;
  cv::Size size;
  std::vector<std::uint8_t> last;
  void record(const std::vector<std::uint8_t>& jpeg, cv::Size sz, MonoTime stamp) override {
    at.push_back(stamp);
    size = sz;
    last = jpeg;
  }
};

// Texture JPEG cannot keep exactly.
cv::Mat noise(cv::Size size) {
  cv::Mat m(size, CV_8UC3);
  cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(255));
  return m;
}

struct Bench {
  ManualClock clock;
  test::ManualPacer pacer{clock};
  Channels ch;
  ScriptedSource src;
  Recorded rec;
  TripleBuffer<CameraImage> frames;
  Bench() {
    frames.init([](CameraImage& f) { f.bgr.create(cv::Size(160, 120), CV_8UC3); });
  }
};

}  // namespace

TEST_CASE("CameraReader: a frame reaches the frame cell at the calibration's size, stamped") {
  Bench b;
  CameraReader r(b.src, b.frames, b.ch, b.clock, b.pacer, nullptr, 0.0, 0);
  const MonoTime t = b.clock.now();
  b.src.frame(t, 7, cv::Mat(240, 320, CV_8UC3, cv::Scalar(10, 20, 30)));
  CHECK(r.step(100));
  REQUIRE(b.frames.take());
  const CameraImage& img = b.frames.front();
  CHECK(img.bgr.size() == cv::Size(160, 120));
  CHECK(img.stamp == t);
  CHECK(img.seq == 7);
  CHECK(img.sender_t_ns == to_ns(t) - 1000);
  CHECK(img.bgr.at<cv::Vec3b>(60, 80) == cv::Vec3b(10, 20, 30));
  CHECK(b.ch.camera_t_ns.load() == to_ns(t));
}

TEST_CASE("CameraReader: a gray frame becomes BGR") {
  Bench b;
  CameraReader r(b.src, b.frames, b.ch, b.clock, b.pacer, nullptr, 0.0, 0);
  b.src.frame(b.clock.now(), 1, cv::Mat(120, 160, CV_8UC1, cv::Scalar(77)));
  CHECK(r.step(100));
  REQUIRE(b.frames.take());
  CHECK(b.frames.front().bgr.at<cv::Vec3b>(5, 5) == cv::Vec3b(77, 77, 77));
}

TEST_CASE("CameraReader: timeouts publish nothing; a lost source waits instead of spinning") {
  Bench b;
  CameraReader r(b.src, b.frames, b.ch, b.clock, b.pacer, nullptr, 0.0, 0);
  const MonoTime t0 = b.clock.now();
  CHECK_FALSE(r.step(100));  // timeout: the source waited, we do not
  CHECK(b.clock.now() == t0);
  b.src.script.emplace_back(camera::GrabStatus::kLost, camera::CameraFrame{});
  b.src.script.emplace_back(camera::GrabStatus::kEndOfStream, camera::CameraFrame{});
  CHECK_FALSE(r.step(100));
  CHECK(b.clock.now() == t0 + 100ms);
  CHECK_FALSE(r.step(100));
  CHECK(b.clock.now() == t0 + 200ms);
  CHECK_FALSE(b.frames.take());
  CHECK(b.ch.camera_t_ns.load() == 0);
}

TEST_CASE("CameraReader: camera.record_hz republishes at most at that rate, none when 0") {
  Bench b;
  CameraReader r(b.src, b.frames, b.ch, b.clock, b.pacer, &b.rec, 5.0, 90);  // every 200 ms
  const MonoTime t0 = b.clock.now();
  for (int i = 0; i < 10; ++i)  // 30 Hz frames for 300 ms
    b.src.frame(t0 + i * 33ms, static_cast<std::uint64_t>(i), cv::Mat(120, 160, CV_8UC3));
  for (int i = 0; i < 10; ++i)
    CHECK(r.step(100));
  REQUIRE(b.rec.at.size() == 2);
  CHECK(b.rec.at[0] == t0);
  CHECK(b.rec.at[1] == t0 + 7 * 33ms);  // the first frame at or after t0 + 200 ms
  CHECK(b.rec.size == cv::Size(160, 120));
  CHECK(r.frames() == 10);
  CHECK(r.recorded() == 2);

  Bench off;
  CameraReader quiet(off.src, off.frames, off.ch, off.clock, off.pacer, &off.rec, 0.0, 90);
  off.src.frame(off.clock.now(), 1, cv::Mat(120, 160, CV_8UC3));
  CHECK(quiet.step(100));
  CHECK(off.rec.at.empty());
}

TEST_CASE("CameraReader: a video camera's frame reaches perception through JPEG, and is recorded") {
  Bench b;
  CameraReader r(b.src, b.frames, b.ch, b.clock, b.pacer, &b.rec, 10.0, 90);
  const cv::Mat raw = noise(cv::Size(160, 120));
  b.src.frame(b.clock.now(), 1, raw.clone());
  const uchar* cell = b.frames.back().bgr.data;
  REQUIRE(r.step(100));
  REQUIRE(b.frames.take());
  const cv::Mat& got = b.frames.front().bgr;
  CHECK(got.data == cell);  // decoded into the cell's own buffer
  std::vector<std::uint8_t> jpeg;
  REQUIRE(cv::imencode(".jpg", raw, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90}));
  const cv::Mat expect = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  CHECK(cv::norm(got, raw, cv::NORM_INF) > 0);      // JPEG changed it ...
  CHECK(cv::norm(got, expect, cv::NORM_INF) == 0);  // ... exactly as a decoded recording is
  // The recording holds the bytes perception's pixels came from.
  REQUIRE(b.rec.at.size() == 1);
  CHECK(b.rec.last == jpeg);
  CHECK(b.rec.size == cv::Size(160, 120));
  CHECK(r.jpeg_failures() == 0);
  // The same image again is the same after JPEG: the freeze check still sees a repeat.
  b.src.frame(b.clock.now() + 100ms, 2, raw.clone());
  REQUIRE(r.step(100));
  CHECK(r.repeats() == 1);

  // Quality 0 (an LCM camera): the frame as it came, and nothing recorded.
  Bench lcm;
  CameraReader plain(lcm.src, lcm.frames, lcm.ch, lcm.clock, lcm.pacer, &lcm.rec, 10.0, 0);
  lcm.src.frame(lcm.clock.now(), 1, raw.clone());
  REQUIRE(plain.step(100));
  REQUIRE(lcm.frames.take());
  CHECK(cv::norm(lcm.frames.front().bgr, raw, cv::NORM_INF) == 0);
  CHECK(lcm.rec.at.empty());
}

TEST_CASE("CameraReader: a frame with the previous frame's image is fresh but not changed") {
  Bench b;
  CameraReader r(b.src, b.frames, b.ch, b.clock, b.pacer, nullptr, 0.0, 0);
  const MonoTime t0 = b.clock.now();
  const cv::Mat grey(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  b.src.frame(t0, 1, grey.clone());
  REQUIRE(r.step(100));
  CHECK(b.ch.camera_changed_t_ns.load() == to_ns(t0));
  // The same image again (a frozen capture re-sending its buffer): new stamp and sequence.
  const MonoTime t1 = t0 + 100ms;
  b.src.frame(t1, 2, grey.clone());
  REQUIRE(r.step(100));
  CHECK(b.ch.camera_t_ns.load() == to_ns(t1));
  CHECK(b.ch.camera_changed_t_ns.load() == to_ns(t0));
  CHECK(r.repeats() == 1);
  // One pixel differs: a new image.
  cv::Mat moved = grey.clone();
  moved.at<cv::Vec3b>(119, 159) = cv::Vec3b(91, 90, 90);
  const MonoTime t2 = t0 + 200ms;
  b.src.frame(t2, 3, moved);
  REQUIRE(r.step(100));
  CHECK(b.ch.camera_changed_t_ns.load() == to_ns(t2));
  CHECK(r.repeats() == 1);
}
