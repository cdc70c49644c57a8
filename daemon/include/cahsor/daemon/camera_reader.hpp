#pragma once
// The camera thread's body. step() grabs the newest frame from the source (V4L2, file or LCM),
// converts it to BGR at the calibration's size into the frame cell (TripleBuffer<CameraImage>, read
// by perception) and stamps camera_t_ns, and camera_changed_t_ns when the image is not the one
// before it (the supervisor's camera-freeze check: supervisor.hpp CameraFreezeWatch). A V4L2 or
// file camera's frames (jpeg_quality > 0) pass through JPEG at camera.jpeg_quality before
// perception sees them: the heads are trained on recorded frames, which are JPEG, so perception
// must cut the same pixels the dataset builder cuts. With camera.record_hz > 0 the same JPEG bytes
// go, at most at that rate, to a FrameRecorder (the daemon's publishes them on camera.channel, so a
// V4L2 or file camera is in the recording too; the configuration allows record_hz only for such a
// camera). An LCM camera's frames are the recording's own, so they are used as they come
// (jpeg_quality 0). A lost or ended source returns at once, so step() then waits 100 ms: no
// spinning. Not a hot thread: the JPEG codecs allocate per frame (reported, not asserted).

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/bridge/camera/frame_source.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/thread_runner.hpp"
#include "cahsor/daemon/triple_buffer.hpp"

namespace cahsor::daemon {

// Where the recorded frames go (LcmFrameRecorder in the daemon, a capture in tests).
class FrameRecorder {
 public:
  virtual ~FrameRecorder() = default;
  // `jpeg`: the frame perception got, encoded (size: its width and height).
  virtual void record(const std::vector<std::uint8_t>& jpeg, cv::Size size, MonoTime stamp) = 0;
};

// camera.record_hz frames as JPEG image_t on an LCM channel.
class LcmFrameRecorder final : public FrameRecorder {
 public:
  LcmFrameRecorder(const std::string& lcm_url, const std::string& channel);
  void record(const std::vector<std::uint8_t>& jpeg, cv::Size size, MonoTime stamp) override;

 private:
  bridge::camera::LcmImagePublisher pub_;
};

// The source camera.source/device/channel names (throws naming the device when it cannot open).
std::unique_ptr<bridge::camera::FrameSource> open_camera(const DaemonConfig& cfg,
                                                         const Clock& clock);

class CameraReader {
 public:
  // `recorder` may be null (camera.record_hz = 0); it needs jpeg_quality > 0 (1..100; 0: frames
  // as they come). `frames` is shaped by its owner.
  CameraReader(bridge::camera::FrameSource& source, TripleBuffer<CameraImage>& frames, Channels& ch,
               const Clock& clock, Pacer& pacer, FrameRecorder* recorder, double record_hz,
               int jpeg_quality);
  // Waits up to timeout_ms for a frame; false when none came.
  bool step(int timeout_ms);
  std::uint64_t frames() const { return frames_; }
  std::uint64_t recorded() const { return recorded_; }
  // Frames whose image hashed equal to the previous frame's (the same image again).
  std::uint64_t repeats() const { return repeats_; }
  // Frames dropped because the JPEG pass failed (none expected: a codec fault).
  std::uint64_t jpeg_failures() const { return jpeg_failures_; }

 private:
  void convert(const bridge::camera::CameraFrame& frame, CameraImage& img);
  bool through_jpeg(cv::Mat& bgr);

  bridge::camera::FrameSource& src_;
  TripleBuffer<CameraImage>& cell_;
  Channels& ch_;
  const Clock& clock_;
  Pacer& pacer_;
  FrameRecorder* recorder_;
  Duration record_period_{};
  MonoTime next_record_{};
  int jpeg_quality_;
  bridge::camera::CameraFrame frame_;
  cv::Mat color_;
  std::vector<std::uint8_t> jpeg_;
  std::size_t last_print_ = 0;
  std::uint64_t frames_ = 0, recorded_ = 0, repeats_ = 0, jpeg_failures_ = 0;
};

}  // namespace cahsor::daemon
