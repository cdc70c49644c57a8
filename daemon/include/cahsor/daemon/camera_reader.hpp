#pragma once
// The camera thread's body. step() grabs the newest frame from the source (V4L2, file or LCM),
// converts it to BGR at the calibration's size into the frame cell (TripleBuffer<CameraImage>, read
// by perception) and stamps camera_t_ns, and camera_changed_t_ns when the image is not the one
// before it (the supervisor's camera-freeze check: supervisor.hpp CameraFreezeWatch). With
// camera.record_hz > 0 it also hands that image, at most at that rate, to a FrameRecorder (the
// daemon's publishes it as JPEG on camera.channel, so a V4L2 or file camera is in the recording
// too; the configuration allows record_hz only for such a camera). A lost or ended source returns
// at once, so step() then waits 100 ms: no spinning. Not a hot thread: the JPEG codecs allocate per
// frame (reported, not asserted).

#include <memory>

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
  virtual void record(const cv::Mat& bgr, MonoTime stamp) = 0;
};

// camera.record_hz frames as JPEG image_t on an LCM channel.
class LcmFrameRecorder final : public FrameRecorder {
 public:
  LcmFrameRecorder(const std::string& lcm_url, const std::string& channel);
  void record(const cv::Mat& bgr, MonoTime stamp) override;

 private:
  bridge::camera::LcmImagePublisher pub_;
};

// The source camera.source/device/channel names (throws naming the device when it cannot open).
std::unique_ptr<bridge::camera::FrameSource> open_camera(const DaemonConfig& cfg,
                                                         const Clock& clock);

class CameraReader {
 public:
  // `recorder` may be null (camera.record_hz = 0). `frames` is shaped by its owner.
  CameraReader(bridge::camera::FrameSource& source, TripleBuffer<CameraImage>& frames, Channels& ch,
               const Clock& clock, Pacer& pacer, FrameRecorder* recorder, double record_hz);
  // Waits up to timeout_ms for a frame; false when none came.
  bool step(int timeout_ms);
  std::uint64_t frames() const { return frames_; }
  std::uint64_t recorded() const { return recorded_; }
  // Frames whose image hashed equal to the previous frame's (the same image again).
  std::uint64_t repeats() const { return repeats_; }

 private:
  void convert(const bridge::camera::CameraFrame& frame, CameraImage& img);

  bridge::camera::FrameSource& src_;
  TripleBuffer<CameraImage>& cell_;
  Channels& ch_;
  const Clock& clock_;
  Pacer& pacer_;
  FrameRecorder* recorder_;
  Duration record_period_{};
  MonoTime next_record_{};
  bridge::camera::CameraFrame frame_;
  cv::Mat color_, recorded_img_;
  std::size_t last_print_ = 0;
  std::uint64_t frames_ = 0, recorded_ = 0, repeats_ = 0;
};

}  // namespace cahsor::daemon
