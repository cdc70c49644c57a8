#include "cahsor/bridge/camera/frame_source.hpp"

#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "cahsor/image_t.hpp"

namespace cahsor::bridge::camera {

const char* to_string(GrabStatus s) {
  switch (s) {
    case GrabStatus::kFrame:
      return "frame";
    case GrabStatus::kTimeout:
      return "timeout";
    case GrabStatus::kEndOfStream:
      return "end_of_stream";
    case GrabStatus::kLost:
      return "lost";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
struct VideoCaptureSource::Impl {
  cv::VideoCapture cap;
};

VideoCaptureSource::VideoCaptureSource(CameraConfig config, const Clock& clock)
    : impl_(std::make_unique<Impl>()), config_(std::move(config)), clock_(&clock) {
  next_attempt_ = clock_->now();
}

VideoCaptureSource::~VideoCaptureSource() = default;

bool VideoCaptureSource::is_open() const {
  return impl_->cap.isOpened();
}

bool VideoCaptureSource::open() {
  ++counters_.opens;
  try {
    bool ok = false;
    switch (config_.kind) {
      case CameraSourceKind::kV4l2:
        ok = impl_->cap.open(config_.uri, cv::CAP_V4L2);
        if (ok) {
          if (config_.fourcc.size() == 4) {
            impl_->cap.set(cv::CAP_PROP_FOURCC,
                           cv::VideoWriter::fourcc(config_.fourcc[0], config_.fourcc[1],
                                                   config_.fourcc[2], config_.fourcc[3]));
          }
          if (config_.width > 0) impl_->cap.set(cv::CAP_PROP_FRAME_WIDTH, config_.width);
          if (config_.height > 0) impl_->cap.set(cv::CAP_PROP_FRAME_HEIGHT, config_.height);
          if (config_.fps > 0) impl_->cap.set(cv::CAP_PROP_FPS, config_.fps);
          impl_->cap.set(cv::CAP_PROP_BUFFERSIZE, 1);  // latest frame, not a backlog
        }
        break;
      case CameraSourceKind::kGStreamer:
        ok = impl_->cap.open(config_.uri, cv::CAP_GSTREAMER);
        break;
      case CameraSourceKind::kFile:
        // FFMPEG explicitly: CAP_ANY tries GStreamer first (Debian's OpenCV 4.6 has a GStreamer
        // backend that fails on plain files, with warnings).
        ok = impl_->cap.open(config_.uri, cv::CAP_FFMPEG);
        break;
      case CameraSourceKind::kLcm:
        error_ = "an LCM camera needs LcmImageSource, not VideoCaptureSource";
        return false;
    }
    if (!ok) {
      error_ = "cannot open camera '" + config_.uri + "'";
      return false;
    }
  } catch (const cv::Exception& e) {
    error_ = "cannot open camera '" + config_.uri + "': " + e.what();
    return false;
  }
  return true;
}

GrabStatus VideoCaptureSource::grab(CameraFrame& out, int /*timeout_ms*/) {
  if (!impl_->cap.isOpened()) {
    if (clock_->now() < next_attempt_) return GrabStatus::kLost;
    if (!open()) {
      ++counters_.failures;
      next_attempt_ = clock_->now() + std::chrono::seconds(1);
      return GrabStatus::kLost;
    }
  }
  try {
    cv::Mat img;
    bool ok = impl_->cap.read(img);
    if ((!ok || img.empty()) && config_.kind == CameraSourceKind::kFile && config_.loop_file) {
      impl_->cap.set(cv::CAP_PROP_POS_FRAMES, 0);
      ok = impl_->cap.read(img);
    }
    const MonoTime t = clock_->now();  // right after the frame was dequeued
    if (!ok || img.empty()) {
      if (config_.kind == CameraSourceKind::kFile) return GrabStatus::kEndOfStream;
      ++counters_.failures;
      error_ = "camera '" + config_.uri + "' stopped delivering frames";
      impl_->cap.release();
      next_attempt_ = t + std::chrono::seconds(1);
      return GrabStatus::kLost;
    }
    out.stamp = t;
    out.sender_t_ns = 0;
    out.seq = ++seq_;
    out.image = img;
    ++counters_.frames;
    return GrabStatus::kFrame;
  } catch (const cv::Exception& e) {
    ++counters_.failures;
    error_ = std::string("camera read failed: ") + e.what();
    impl_->cap.release();
    next_attempt_ = clock_->now() + std::chrono::seconds(1);
    return GrabStatus::kLost;
  }
}

// ---------------------------------------------------------------------------------------------
bool encode_jpeg(const cv::Mat& image, int quality, std::vector<std::uint8_t>& out) {
  try {
    return cv::imencode(".jpg", image, out, {cv::IMWRITE_JPEG_QUALITY, quality});
  } catch (const cv::Exception&) {
    return false;
  }
}

bool decode_image(std::int8_t encoding, int width, int height,
                  const std::vector<std::uint8_t>& data, cv::Mat& out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (encoding == cahsor::image_t::ENCODING_JPEG) {
    try {
      cv::Mat img = cv::imdecode(data, cv::IMREAD_COLOR);
      if (img.empty())
        return fail("JPEG payload of " + std::to_string(data.size()) + " bytes does not decode");
      if ((width > 0 && img.cols != width) || (height > 0 && img.rows != height)) {
        return fail("JPEG is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                    ", message says " + std::to_string(width) + "x" + std::to_string(height));
      }
      out = img;
      return true;
    } catch (const cv::Exception& e) {
      return fail(std::string("JPEG decode: ") + e.what());
    }
  }
  if (encoding == cahsor::image_t::ENCODING_RAW_BGR8) {
    if (width <= 0 || height <= 0 ||
        data.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3) {
      return fail("raw BGR8 payload of " + std::to_string(data.size()) + " bytes does not match " +
                  std::to_string(width) + "x" + std::to_string(height));
    }
    out = cv::Mat(height, width, CV_8UC3, const_cast<std::uint8_t*>(data.data())).clone();
    return true;
  }
  return fail("unknown image encoding " + std::to_string(encoding));
}

// ---------------------------------------------------------------------------------------------
struct LcmImageSource::Impl {
  CameraConfig config;
  const Clock* clock;
  lcm::LCM lcm;
  SourceCounters counters;
  bool have = false;
  CameraFrame latest;
  std::string error;
  lcm_subscription_t* sub = nullptr;
  Impl(CameraConfig c, const Clock& clk) : config(std::move(c)), clock(&clk), lcm(config.uri) {}
  // The C API directly: lcm-cpp's member-function subscription trips UBSan's vptr check
  // (a false positive in LCM 1.3.1's header).
  static void on_message(const lcm_recv_buf_t* rbuf, const char*, void* self) {
    static_cast<Impl*>(self)->handle(rbuf->data, rbuf->data_size);
  }
  void handle(const void* data, unsigned size) {
    const MonoTime now = clock->now();
    cahsor::image_t m;
    if (m.decode(data, 0, size) < 0) {
      ++counters.decode_errors;
      error = "undecodable image_t on " + config.channel;
      return;
    }
    cv::Mat img;
    std::string why;
    if (!decode_image(m.encoding, m.width, m.height, m.data, img, &why)) {
      ++counters.decode_errors;
      error = why;
      return;
    }
    latest.stamp = now;
    latest.sender_t_ns = m.t_ns;
    latest.seq = ++counters.frames;
    latest.image = img;
    have = true;
  }
};

LcmImageSource::LcmImageSource(CameraConfig config, const Clock& clock) {
  const std::string url = config.uri;
  impl_ = std::make_unique<Impl>(std::move(config), clock);
  if (!impl_->lcm.good()) {
    error_ = "cannot open LCM at " + url;
    return;
  }
  impl_->sub = lcm_subscribe(impl_->lcm.getUnderlyingLCM(), impl_->config.channel.c_str(),
                             &Impl::on_message, impl_.get());
  lcm_subscription_set_queue_capacity(impl_->sub, 4);  // frames are big; the newest matters
}

LcmImageSource::~LcmImageSource() {
  if (impl_->sub) lcm_unsubscribe(impl_->lcm.getUnderlyingLCM(), impl_->sub);
}

bool LcmImageSource::good() const {
  return impl_->lcm.good();
}

const SourceCounters& LcmImageSource::counters() const {
  return impl_->counters;
}

GrabStatus LcmImageSource::grab(CameraFrame& out, int timeout_ms) {
  if (!impl_->lcm.good()) return GrabStatus::kLost;
  impl_->have = false;
  if (impl_->lcm.handleTimeout(timeout_ms) > 0) {
    while (impl_->lcm.handleTimeout(0) > 0) {
    }
  }
  if (!impl_->error.empty()) error_ = impl_->error;
  if (!impl_->have) return GrabStatus::kTimeout;
  out = impl_->latest;
  return GrabStatus::kFrame;
}

// ---------------------------------------------------------------------------------------------
struct LcmImagePublisher::Impl {
  Impl(const std::string& url, std::string ch, std::string id, int q)
      : lcm(url), channel(std::move(ch)), frame_id(std::move(id)), quality(q) {}
  lcm::LCM lcm;
  std::string channel, frame_id;
  int quality;
  std::int64_t seq = 0;
};

LcmImagePublisher::LcmImagePublisher(const std::string& lcm_url, std::string channel,
                                     std::string frame_id, int jpeg_quality)
    : impl_(
          std::make_unique<Impl>(lcm_url, std::move(channel), std::move(frame_id), jpeg_quality)) {}
LcmImagePublisher::~LcmImagePublisher() = default;
bool LcmImagePublisher::good() const {
  return impl_->lcm.good();
}

bool LcmImagePublisher::publish(const cv::Mat& image, MonoTime capture_time) {
  std::vector<std::uint8_t> jpeg;
  if (!encode_jpeg(image, impl_->quality, jpeg)) return false;
  return publish_jpeg(jpeg, image.size(), capture_time);
}

bool LcmImagePublisher::publish_jpeg(const std::vector<std::uint8_t>& jpeg, cv::Size size,
                                     MonoTime capture_time) {
  cahsor::image_t m;
  m.data = jpeg;
  m.t_ns = to_ns(capture_time);
  m.seq = ++impl_->seq;
  m.frame_id = impl_->frame_id;
  m.width = size.width;
  m.height = size.height;
  m.encoding = cahsor::image_t::ENCODING_JPEG;
  m.size = static_cast<std::int32_t>(m.data.size());
  return impl_->lcm.publish(impl_->channel, &m) == 0;
}

}  // namespace cahsor::bridge::camera
