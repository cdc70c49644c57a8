#pragma once
// Camera frame sources. Each frame is stamped with the monotonic time right after the capture
// call returned (VideoCapture) or at LCM reception. Sources never throw out of grab(); a failed
// device reports kLost and is reopened by the next grab() after a back-off.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/bridge/camera/camera_config.hpp"
#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge::camera {

struct CameraFrame {
  MonoTime stamp{};              // capture (reception) time on this host
  std::int64_t sender_t_ns = 0;  // LCM: the sender's capture time (same host: comparable)
  std::uint64_t seq = 0;         // frames delivered by this source
  cv::Mat image;                 // 8-bit BGR (CV_8UC3) or gray (CV_8UC1)
};

enum class GrabStatus : std::uint8_t {
  kFrame,
  kTimeout,      // nothing within the timeout (LCM)
  kEndOfStream,  // file ended (not looping)
  kLost,         // device could not be opened or stopped delivering; will retry
};
const char* to_string(GrabStatus s);

struct SourceCounters {
  std::uint64_t frames = 0;
  std::uint64_t failures = 0;       // failed opens or reads
  std::uint64_t decode_errors = 0;  // LCM: undecodable image payloads
  std::uint64_t opens = 0;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual GrabStatus grab(CameraFrame& out, int timeout_ms) = 0;
  virtual const SourceCounters& counters() const = 0;
  virtual const std::string& last_error() const = 0;
};

// V4L2 device, GStreamer pipeline or video file through cv::VideoCapture.
class VideoCaptureSource final : public FrameSource {
 public:
  explicit VideoCaptureSource(CameraConfig config, const Clock& clock = SteadyClock::instance());
  ~VideoCaptureSource() override;
  GrabStatus grab(CameraFrame& out, int timeout_ms) override;
  const SourceCounters& counters() const override { return counters_; }
  const std::string& last_error() const override { return error_; }
  bool is_open() const;

 private:
  bool open();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  CameraConfig config_;
  const Clock* clock_;
  SourceCounters counters_;
  std::string error_;
  MonoTime next_attempt_{};
  std::uint64_t seq_ = 0;
};

// Frames published as cahsor::image_t (JPEG or raw BGR) on an LCM channel.
class LcmImageSource final : public FrameSource {
 public:
  explicit LcmImageSource(CameraConfig config, const Clock& clock = SteadyClock::instance());
  ~LcmImageSource() override;
  bool good() const;                                           // LCM opened
  GrabStatus grab(CameraFrame& out, int timeout_ms) override;  // newest frame, older dropped
  const SourceCounters& counters() const override;
  const std::string& last_error() const override { return error_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string error_;
};

// Pure image_t payload helpers (no LCM I/O): the bytes of an encoded message and back.
// quality: JPEG quality 1..100.
bool encode_jpeg(const cv::Mat& image, int quality, std::vector<std::uint8_t>& out);
// Decodes the image data of an image_t; false with a reason in error on failure.
bool decode_image(std::int8_t encoding, int width, int height,
                  const std::vector<std::uint8_t>& data, cv::Mat& out, std::string* error);

// Publishes frames as image_t (camera bridge process, the simulator, tests).
class LcmImagePublisher {
 public:
  explicit LcmImagePublisher(const std::string& lcm_url, std::string channel,
                             std::string frame_id = "front", int jpeg_quality = 90);
  ~LcmImagePublisher();
  bool good() const;
  bool publish(const cv::Mat& image, MonoTime capture_time);  // encoded at the quality above
  // An image encoded already (encode_jpeg), published as it is.
  bool publish_jpeg(const std::vector<std::uint8_t>& jpeg, cv::Size size, MonoTime capture_time);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cahsor::bridge::camera
