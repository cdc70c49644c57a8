#include "cahsor/daemon/camera_reader.hpp"

#include <functional>
#include <string_view>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace cahsor::daemon {

namespace camera = bridge::camera;
using namespace std::chrono_literals;

LcmFrameRecorder::LcmFrameRecorder(const std::string& lcm_url, const std::string& channel)
    : pub_(lcm_url, channel) {}

void LcmFrameRecorder::record(const std::vector<std::uint8_t>& jpeg, cv::Size size,
                              MonoTime stamp) {
  pub_.publish_jpeg(jpeg, size, stamp);
}

std::unique_ptr<camera::FrameSource> open_camera(const DaemonConfig& cfg, const Clock& clock) {
  camera::CameraConfig cc;
  if (cfg.camera.source == "video") {
    cc.kind = cfg.camera.device.starts_with("/dev/") ? camera::CameraSourceKind::kV4l2
                                                     : camera::CameraSourceKind::kFile;
    cc.uri = cfg.camera.device;
    return std::make_unique<camera::VideoCaptureSource>(cc, clock);
  }
  cc.kind = camera::CameraSourceKind::kLcm;
  cc.uri = cfg.telemetry.lcm_url;
  cc.channel = cfg.camera.channel;
  return std::make_unique<camera::LcmImageSource>(cc, clock);
}

CameraReader::CameraReader(camera::FrameSource& source, TripleBuffer<CameraImage>& frames,
                           Channels& ch, const Clock& clock, Pacer& pacer, FrameRecorder* recorder,
                           double record_hz, int jpeg_quality)
    : src_(source),
      cell_(frames),
      ch_(ch),
      clock_(clock),
      pacer_(pacer),
      recorder_(record_hz > 0 && jpeg_quality > 0 ? recorder : nullptr),
      jpeg_quality_(jpeg_quality),
      color_(frames.back().bgr.size(), CV_8UC3) {
  if (recorder_)
    record_period_ =
        std::chrono::duration_cast<Duration>(std::chrono::duration<double>(1.0 / record_hz));
}

void CameraReader::convert(const camera::CameraFrame& frame, CameraImage& img) {
  const cv::Mat* in = &frame.image;
  if (in->type() == CV_8UC1) {
    cv::cvtColor(*in, color_, cv::COLOR_GRAY2BGR);
    in = &color_;
  }
  if (in->size() == img.bgr.size())
    in->copyTo(img.bgr);
  else
    cv::resize(*in, img.bgr, img.bgr.size(), 0, 0, cv::INTER_AREA);
  img.stamp = frame.stamp;
  img.sender_t_ns = frame.sender_t_ns;
  img.seq = frame.seq;
}

// Encodes the frame into jpeg_ and decodes it back in place: the frame cell's image keeps its
// buffer (imdecode's Mat::create is a no-op at the same size and type).
bool CameraReader::through_jpeg(cv::Mat& bgr) {
  if (!camera::encode_jpeg(bgr, jpeg_quality_, jpeg_)) return false;
  const uchar* before = bgr.data;
  try {
    cv::imdecode(jpeg_, cv::IMREAD_COLOR, &bgr);
  } catch (const cv::Exception&) {
    return false;
  }
  return bgr.data == before && bgr.type() == CV_8UC3;
}

namespace {

// The converted image's bytes (what perception cuts from), hashed: equal hashes of consecutive
// frames mean the camera sent the same image again (a collision costs one missed change). The
// frame cell's images are allocated whole (Mat::create), so their rows are contiguous.
std::size_t fingerprint(const cv::Mat& bgr) {
  return std::hash<std::string_view>{}(
      std::string_view(reinterpret_cast<const char*>(bgr.data), bgr.total() * bgr.elemSize()));
}

}  // namespace

bool CameraReader::step(int timeout_ms) {
  const camera::GrabStatus got = src_.grab(frame_, timeout_ms);
  if (got == camera::GrabStatus::kLost || got == camera::GrabStatus::kEndOfStream)
    pacer_.sleep_until(clock_.now() + 100ms);  // these return at once: no spinning
  if (got != camera::GrabStatus::kFrame || frame_.image.empty()) return false;
  CameraImage& img = cell_.back();
  convert(frame_, img);
  if (jpeg_quality_ > 0 && !through_jpeg(img.bgr)) {
    ++jpeg_failures_;
    return false;
  }
  const bool record = recorder_ && frame_.stamp >= next_record_;
  const cv::Size size = img.bgr.size();
  const std::size_t print = fingerprint(img.bgr);
  const bool changed = frames_ == 0 || print != last_print_;
  last_print_ = print;
  cell_.publish();
  if (changed)
    ch_.camera_changed_t_ns.store(to_ns(frame_.stamp), std::memory_order_release);
  else
    ++repeats_;
  ch_.camera_t_ns.store(to_ns(frame_.stamp), std::memory_order_release);
  ++frames_;
  if (record) {  // after perception has the frame
    recorder_->record(jpeg_, size, frame_.stamp);
    next_record_ = frame_.stamp + record_period_;
    ++recorded_;
  }
  return true;
}

}  // namespace cahsor::daemon
