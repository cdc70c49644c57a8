#include "cahsor/dataset/recording.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>

#include "cahsor/bridge/gps/gnss_framer.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "cahsor/can_frame_batch_t.hpp"
#include "cahsor/image_t.hpp"
#include "cahsor/serial_chunk_t.hpp"

namespace cahsor::dataset {

namespace hunter = bridge::hunter;
namespace imu = bridge::imu;
namespace gps = bridge::gps;
namespace wit = bridge::imu::witmotion;

namespace {

constexpr std::size_t kMaxWarnings = 20;
constexpr double kWeek = 604800.0;

double seconds(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-9;
}

// Maps positions in a serial stream back to the log event that carried them, for messages.
class ChunkIndex {
 public:
  void add(std::uint64_t stream_offset, std::uint64_t event_offset) {
    chunks_.emplace_back(stream_offset, event_offset);
  }
  std::uint64_t event_of(std::uint64_t stream_offset) const {
    auto it = std::upper_bound(chunks_.begin(), chunks_.end(),
                               std::make_pair(stream_offset, ~std::uint64_t{0}));
    return it == chunks_.begin() ? 0 : std::prev(it)->second;
  }
  void clear() { chunks_.clear(); }

 private:
  std::vector<std::pair<std::uint64_t, std::uint64_t>> chunks_;
};

struct Decoder;

// IMU raw bytes -> samples (vehicle frame).
struct ImuStream final : wit::PacketListener, imu::SampleListener {
  Decoder* dec = nullptr;
  imu::Mounting mounting;
  wit::WitMotionParser parser;
  imu::ImuAssembler assembler{*this};
  ChunkIndex index;
  std::uint64_t fed = 0;  // bytes fed to the parser since its last reset (its stream offsets)
  void on_packet(const wit::Packet& p) override { assembler.on_packet(p); }
  void on_skip(const wit::Skip& s) override;
  void on_sample(const imu::ImuSample& s) override;
  void restart() {
    parser.finish(*this);
    assembler.flush();
    parser.reset();
    assembler.reset();
    index.clear();
    fed = 0;
  }
};

struct GpsStream final : gps::FixListener {
  Decoder* dec = nullptr;
  gps::GnssDecoder decoder{*this};
  ChunkIndex index;
  std::uint64_t fed = 0;
  std::uint64_t event = 0;  // log offset of the chunk being fed
  void on_fix(const gps::GnssFix& f) override;
  void on_frame_skip(const gps::FrameSkip& s) override;
  void on_decode_error(const gps::Frame& f, const char* what) override;
  void restart() {
    decoder.finish();
    decoder.reset();
    index.clear();
    fed = 0;
  }
};

// Continuity of one raw serial channel (the daemon's raw chunks carry the device's stream
// offset; a jump means bytes were lost before publishing, a long silence a reopened device).
struct RawContinuity {
  bool started = false;
  std::uint64_t expected = 0;
  double last_t = 0;
  std::string device;
};

struct Fix {
  gps::GnssFix fix;
  std::uint64_t event = 0;
};

struct Decoder {
  Recording& rec;
  const RecordingOptions& opt;
  ImuStream imu_stream;
  GpsStream gps_stream;
  RawContinuity imu_raw, gps_raw;
  std::vector<Fix> fixes;
  std::uint64_t event = 0;  // offset of the event being decoded

  Decoder(Recording& r, const RecordingOptions& o) : rec(r), opt(o) {
    imu_stream.dec = this;
    imu_stream.mounting = imu::Mounting(o.imu_mounting);
    gps_stream.dec = this;
  }

  void warn(std::uint64_t offset, std::string what) {
    if (rec.warnings.size() < kMaxWarnings)
      rec.warnings.push_back({rec.path, offset, std::move(what)});
  }
  void error(std::uint64_t offset, std::string what) {
    rec.errors.push_back({rec.path, offset, std::move(what)});
  }

  template <typename Msg>
  bool decode(const LogEvent& ev, Msg& m, const char* type) {
    const int n = m.decode(ev.data.data(), 0, static_cast<int>(ev.data.size()));
    if (n == static_cast<int>(ev.data.size())) return true;
    error(ev.offset, std::string(ev.channel) + ": not a valid " + type + " message (" +
                         std::to_string(ev.data.size()) + " bytes; LCM decode " +
                         (n < 0 ? std::string("failed") : "used " + std::to_string(n)) + ")");
    return false;
  }

  enum class Raw { kNext, kRestart, kOtherDevice };
  // Whether a chunk continues its stream (kRestart: bytes missing or a long silence).
  Raw continuity(RawContinuity& c, const serial_chunk_t& m, double t, const char* what) {
    Raw r = Raw::kNext;
    if (!c.started) {
      c.device = m.device;
      c.started = true;
    } else if (m.device != c.device) {
      warn(event, std::string(what) + ": chunk from another device '" + m.device + "' (decoding '" +
                      c.device + "' only)");
      return Raw::kOtherDevice;
    } else if (static_cast<std::uint64_t>(m.offset) != c.expected) {
      ++rec.raw_gaps;
      warn(event, std::string(what) + ": stream offset " + std::to_string(m.offset) + " where " +
                      std::to_string(c.expected) +
                      " was next: bytes lost before recording; the parser restarts");
      r = Raw::kRestart;
    } else if (t - c.last_t > opt.stream_gap_s) {
      ++rec.raw_gaps;
      r = Raw::kRestart;  // a reopened device: partial packets do not join across the silence
    }
    c.expected = static_cast<std::uint64_t>(m.offset) + static_cast<std::uint64_t>(m.num_bytes);
    c.last_t = t;
    return r;
  }

  void imu_chunk(const LogEvent& ev) {
    serial_chunk_t m;
    if (!decode(ev, m, "serial_chunk_t")) return;
    const double t = seconds(m.t_ns);
    const Raw r = continuity(imu_raw, m, t, kChannelImuRaw);
    if (r == Raw::kOtherDevice) return;
    if (r == Raw::kRestart) imu_stream.restart();
    imu_stream.index.add(imu_stream.fed, ev.offset);
    imu_stream.fed += m.data.size();
    imu_stream.parser.feed(m.data, from_ns(m.t_ns), imu_stream);
  }

  void gps_chunk(const LogEvent& ev) {
    serial_chunk_t m;
    if (!decode(ev, m, "serial_chunk_t")) return;
    const double t = seconds(m.t_ns);
    const Raw r = continuity(gps_raw, m, t, kChannelGpsRaw);
    if (r == Raw::kOtherDevice) return;
    if (r == Raw::kRestart) gps_stream.restart();
    gps_stream.index.add(gps_stream.fed, ev.offset);
    gps_stream.fed += m.data.size();
    gps_stream.event = ev.offset;
    gps_stream.decoder.feed(m.data, from_ns(m.t_ns));
  }

  void can(const LogEvent& ev, bool tx) {
    can_frame_batch_t b;
    if (!decode(ev, b, "can_frame_batch_t")) return;
    for (const can_frame_t& f : b.frames) {
      bridge::CanFrame frame;
      frame.can_id = static_cast<std::uint32_t>(f.id);
      frame.dlc = static_cast<std::uint8_t>(f.dlc);
      for (int i = 0; i < 8; ++i)
        frame.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(f.data[i]);
      const hunter::DecodeResult r = hunter::HunterCodec::decode_frame(frame);
      if (r.status == hunter::DecodeStatus::kWrongDlc) {
        ++rec.can_bad_frames;
        warn(ev.offset, std::string(ev.channel) + ": " + r.describe());
      }
      if (!r.ok()) continue;
      const double t = seconds(f.t_ns);
      if (tx) {
        if (const auto* c = std::get_if<hunter::MotionCommand>(&*r.message))
          rec.commands.push_back({t, c->speed_mps, c->steer_rad});
      } else if (const auto* m = std::get_if<hunter::MotionState>(&*r.message)) {
        rec.wheel.push_back({t, m->speed_mps, m->steer_rad});
      } else if (const auto* s = std::get_if<hunter::SystemState>(&*r.message)) {
        rec.modes.push_back({t, s->control_mode});
      }
    }
  }

  void camera(const LogEvent& ev) {
    image_t m;
    if (!decode(ev, m, "image_t")) return;
    FrameRecord f;
    f.t = seconds(m.t_ns) - opt.camera_latency_s;
    f.seq = m.seq;
    f.width = m.width;
    f.height = m.height;
    f.encoding = m.encoding;
    f.event_offset = ev.offset;
    rec.frames.push_back(f);
  }

  void count(std::string_view channel) {
    for (auto& c : rec.channels) {
      if (c.channel == channel) {
        ++c.events;
        return;
      }
    }
    rec.channels.push_back({std::string(channel), 1});
  }
};

void ImuStream::on_skip(const wit::Skip& s) {
  dec->rec.imu_skipped_bytes += s.length;
  dec->warn(index.event_of(s.stream_offset), std::string(kChannelImuRaw) + ": " +
                                                 std::to_string(s.length) + " bytes skipped (" +
                                                 wit::to_string(s.reason) + ")");
}

void ImuStream::on_sample(const imu::ImuSample& raw) {
  constexpr std::uint32_t kInertial = imu::field::kAccel | imu::field::kGyro;
  if ((raw.present & kInertial) != kInertial) return;  // a period without both: not a sample
  const imu::ImuSample s = mounting.to_vehicle(raw);
  ImuRecord r;
  r.rx_t = r.t = seconds(to_ns(s.rx_time));
  r.accel = s.accel_mps2;
  r.gyro = s.gyro_rads;
  r.attitude = (s.present & (imu::field::kAttitude | imu::field::kQuaternion)) != 0;
  r.roll = s.roll_rad;
  r.pitch = s.pitch_rad;
  dec->rec.imu.push_back(r);
}

void GpsStream::on_fix(const gps::GnssFix& f) {
  dec->fixes.push_back({f, event});
}

void GpsStream::on_frame_skip(const gps::FrameSkip& s) {
  dec->rec.gps_skipped_bytes += s.length;
  dec->warn(index.event_of(s.stream_offset),
            std::string(kChannelGpsRaw) + ": " + std::to_string(s.length) + " bytes skipped");
}

void GpsStream::on_decode_error(const gps::Frame& f, const char* what) {
  dec->warn(index.event_of(f.stream_offset), std::string(kChannelGpsRaw) + ": " + what);
}

// The receiver's time of the epoch, in seconds of the GPS week (or of the UTC day for NMEA).
std::optional<double> receiver_time(const gps::GnssFix& f) {
  if (f.itow_valid) return f.itow_ms * 1e-3;
  if (f.time_valid) return f.hour * 3600.0 + f.minute * 60.0 + f.second;
  return std::nullopt;
}

// Epoch times of the fixes on the monotonic clock (see recording.hpp).
void epoch_times(std::vector<GpsRecord>& out, const std::vector<Fix>& fixes, double latency) {
  const std::size_t n = fixes.size();
  std::vector<double> rt(n, 0.0);
  std::vector<bool> have(n, false);
  double unwrap = 0, prev = 0;
  bool any = false;
  const double period = fixes.front().fix.itow_valid ? kWeek : 86400.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = receiver_time(fixes[i].fix);
    if (!r) continue;
    if (any && *r + unwrap < prev - period / 2) unwrap += period;
    rt[i] = *r + unwrap;
    prev = rt[i];
    have[i] = any = true;
  }
  // offset(t) = lower envelope of (reception - receiver time): minima over 10 s windows,
  // interpolated between the windows' centres.
  std::vector<std::pair<double, double>> env;  // (reception time, min offset)
  constexpr double kWindow = 10.0;
  std::size_t i = 0;
  while (i < n) {
    while (i < n && !have[i])
      ++i;
    if (i == n) break;
    const double w0 = out[i].rx_t;
    double best = 1e300, sum_t = 0;
    int cnt = 0;
    for (; i < n && out[i].rx_t < w0 + kWindow; ++i) {
      if (!have[i]) continue;
      best = std::min(best, out[i].rx_t - rt[i]);
      sum_t += out[i].rx_t;
      ++cnt;
    }
    env.emplace_back(sum_t / cnt, best);
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!have[k] || env.empty()) {
      out[k].t = out[k].rx_t - latency;
      continue;
    }
    const double x = out[k].rx_t;
    double off = env.front().second;
    if (x >= env.back().first) {
      off = env.back().second;
    } else if (x > env.front().first) {
      auto it = std::upper_bound(env.begin(), env.end(), std::make_pair(x, -1e300));
      const auto& b = *it;
      const auto& a = *std::prev(it);
      off = a.second + (b.second - a.second) * (x - a.first) / (b.first - a.first);
    }
    out[k].t = rt[k] + off - latency;
  }
}

void finish_gps(Recording& rec, const std::vector<Fix>& fixes, const RecordingOptions& opt) {
  if (fixes.empty()) return;
  gps::LocalFrameConfig fc;
  fc.origin = opt.origin;
  gps::LocalFrameTracker tracker(fc);
  rec.gps.reserve(fixes.size());
  for (const Fix& f : fixes) {
    GpsRecord g;
    g.rx_t = seconds(to_ns(f.fix.rx_time));
    g.status = f.fix.status;
    g.position_valid = f.fix.position_valid;
    g.geodetic = {f.fix.lat_deg, f.fix.lon_deg, f.fix.height_ellipsoid_m};
    g.h_acc_m = f.fix.h_acc_valid ? f.fix.h_acc_m : 0.0;
    g.velocity_valid = f.fix.velocity_valid;
    g.vel_enu = gps::enu_from_ned(f.fix.vel_ned_mps);
    g.event_offset = f.event;
    gps::LocalFix lf;
    if (tracker.convert(f.fix, lf)) {
      g.enu = lf.enu_m;
    } else {
      g.position_valid = false;
    }
    rec.gps.push_back(g);
  }
  if (tracker.frame()) rec.frame = *tracker.frame();
  epoch_times(rec.gps, fixes, opt.gps_latency_s);
}

}  // namespace

std::vector<double> regularise_times(const std::vector<double>& rx, double nominal_period,
                                     double gap_factor) {
  const std::size_t n = rx.size();
  std::vector<double> out(rx);
  std::size_t start = 0;
  while (start < n) {
    std::size_t end = start + 1;
    while (end < n && rx[end] - rx[end - 1] <= gap_factor * nominal_period &&
           rx[end] >= rx[end - 1])
      ++end;
    // One unbroken run [start, end): its own period (the clocks differ by ppm), then the lower
    // envelope of rx_j - (j - i) T over a window.
    const std::size_t len = end - start;
    // A +-0.25 s window: long enough to hold reads that were on time, short enough that a lost
    // sample (the following ones a period early on the run's clock) costs only its neighbours.
    const auto w = static_cast<std::size_t>(std::max(1.0, std::round(0.25 / nominal_period)));
    // The run's period from two points on the envelope, the least late sample of its first and
    // of its last quarter second (a fit through all reception times would carry their lateness).
    double period = nominal_period;
    if (len >= 4 * w) {
      auto least_late = [&](std::size_t a, std::size_t b) {
        std::size_t best = a;
        for (std::size_t j = a; j < b; ++j)
          if (rx[j] - static_cast<double>(j) * nominal_period <
              rx[best] - static_cast<double>(best) * nominal_period)
            best = j;
        return best;
      };
      const std::size_t a = least_late(start, start + w), b = least_late(end - w, end);
      const double fit = (rx[b] - rx[a]) / static_cast<double>(b - a);
      if (std::abs(fit - nominal_period) < 0.01 * nominal_period) period = fit;
    }
    // Sliding minimum of v_j = rx_j - j T over j in [i - w, i + w].
    std::deque<std::size_t> q;
    std::size_t next = start;
    for (std::size_t i = start; i < end; ++i) {
      const std::size_t hi = std::min(end - 1, i + w);
      for (; next <= hi; ++next) {
        const double v = rx[next] - static_cast<double>(next - start) * period;
        while (!q.empty() && rx[q.back()] - static_cast<double>(q.back() - start) * period >= v)
          q.pop_back();
        q.push_back(next);
      }
      while (q.front() + w < i)
        q.pop_front();
      out[i] = rx[q.front()] - static_cast<double>(q.front() - start) * period +
               static_cast<double>(i - start) * period;
    }
    start = end;
  }
  return out;
}

Recording read_recording(LogParser& log, const RecordingOptions& options) {
  Recording rec;
  rec.path = log.name();
  rec.bytes = log.size();
  Decoder dec(rec, options);
  LogEvent ev;
  while (log.next(ev)) {
    dec.event = ev.offset;
    dec.count(ev.channel);
    if (ev.channel == kChannelImuRaw)
      dec.imu_chunk(ev);
    else if (ev.channel == kChannelGpsRaw)
      dec.gps_chunk(ev);
    else if (ev.channel == kChannelCanRx)
      dec.can(ev, false);
    else if (ev.channel == kChannelCanTx)
      dec.can(ev, true);
    else if (ev.channel == kChannelCamera)
      dec.camera(ev);
  }
  dec.imu_stream.parser.finish(dec.imu_stream);
  dec.imu_stream.assembler.flush();
  dec.gps_stream.decoder.finish();
  // Framing damage first, then the message-level errors, both in file order.
  std::vector<LogError> all = log.errors();
  all.insert(all.end(), rec.errors.begin(), rec.errors.end());
  std::stable_sort(all.begin(), all.end(),
                   [](const LogError& a, const LogError& b) { return a.offset < b.offset; });
  rec.errors = std::move(all);

  std::vector<double> rx(rec.imu.size());
  for (std::size_t i = 0; i < rec.imu.size(); ++i)
    rx[i] = rec.imu[i].rx_t;
  const std::vector<double> t = regularise_times(rx, 1.0 / options.imu_rate_hz);
  for (std::size_t i = 0; i < rec.imu.size(); ++i)
    rec.imu[i].t = t[i];
  finish_gps(rec, dec.fixes, options);
  auto by_t = [](const auto& a, const auto& b) { return a.t < b.t; };
  std::stable_sort(rec.wheel.begin(), rec.wheel.end(), by_t);
  std::stable_sort(rec.commands.begin(), rec.commands.end(), by_t);
  std::stable_sort(rec.modes.begin(), rec.modes.end(), by_t);
  std::stable_sort(rec.frames.begin(), rec.frames.end(), by_t);
  std::stable_sort(rec.gps.begin(), rec.gps.end(), by_t);
  return rec;
}

}  // namespace cahsor::dataset
