// Camera -> perception -> filter, three threads through the two triple buffers as cahsord wires
// them (frames written in place into preallocated cv::Mat slots, patch sets cut in place). Under
// ThreadSanitizer a slot shared by two sides is reported; in every build a torn frame or patch
// set (patches from two frames) fails the content checks: every frame is one solid grey level.
#include <catch2/catch.hpp>

#include <atomic>
#include <thread>

#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/triple_buffer.hpp"
#include "sim_camera.hpp"

using namespace cahsor;
using namespace cahsor::daemon;

TEST_CASE("perception pipeline: three threads, whole frames and whole patch sets, in order") {
  const CameraCalibrationConfig c = cahsor::daemon::test::sim_camera();
  PerceptionConfig pc;
  pc.grid_rows = 3;
  pc.grid_cols = 5;
  PatchExtractor ex(c, pc);
  TripleBuffer<CameraImage> frames;
  TripleBuffer<PatchSet> patches;
  frames.init([&](CameraImage& f) { f.bgr.create(ex.image_size(), CV_8UC3); });
  patches.init([&](PatchSet& p) { ex.init(p); });

  constexpr std::uint64_t kFrames = 300;
  std::atomic<bool> camera_done{false}, perception_done{false};
  std::thread camera([&] {
    for (std::uint64_t k = 1; k <= kFrames; ++k) {
      CameraImage& img = frames.back();
      img.bgr.setTo(cv::Scalar::all(static_cast<double>(k % 250 + 1)));
      img.seq = k;
      frames.publish();
      std::this_thread::yield();
    }
    camera_done = true;
  });
  std::thread perception([&] {
    std::uint64_t seq = 0;
    for (;;) {
      const bool done = camera_done.load();
      if (frames.take()) {
        const CameraImage& img = frames.front();
        PatchSet& out = patches.back();
        ex.extract(img.bgr, out);
        out.seq = ++seq;
        out.frame_seq = img.seq;
        patches.publish();
      } else if (done) {
        break;
      } else {
        std::this_thread::yield();
      }
    }
    perception_done = true;
  });
  bool whole = true, ordered = true;
  std::uint64_t last_frame = 0, taken = 0;
  auto check = [&] {
    if (!patches.take()) return;
    ++taken;
    const PatchSet& p = patches.front();
    ordered = ordered && p.frame_seq > last_frame;
    last_frame = p.frame_seq;
    const float level = static_cast<float>(p.frame_seq % 250 + 1) / 255.0f;
    for (float v : p.vehicle)
      whole = whole && std::abs(v - level) < 1e-5f;
    for (std::size_t i = 0; i < p.grid_visible.size(); ++i) {
      if (p.grid_visible[i] < 1.0f) continue;  // partly outside the image: black there
      const float* g = p.grid.data() + i * kPatchFloats;
      for (int j = 0; j < kPatchFloats; ++j)
        whole = whole && std::abs(g[j] - level) < 1e-5f;
    }
  };
  while (!perception_done.load())
    check();
  check();
  camera.join();
  perception.join();
  CHECK(whole);
  CHECK(ordered);
  CHECK(taken > 0);
  CHECK(last_frame == kFrames);  // the last frame is always cut and handed over
}
