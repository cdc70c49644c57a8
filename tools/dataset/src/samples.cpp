#include "cahsor/dataset/samples.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cahsor/bridge/camera/frame_source.hpp"
#include "cahsor/features/footprint.hpp"
#include "cahsor/features/labels.hpp"
#include "cahsor/features/patch.hpp"
#include "cahsor/image_t.hpp"

namespace cahsor::dataset {

namespace {
constexpr double kG = 9.80665;
constexpr std::size_t kCacheFrames = 96;

template <typename T>
std::size_t last_at_or_before(const std::vector<T>& v, double t) {
  // Index of the last element with .t <= t, or v.size() when none.
  auto it = std::upper_bound(v.begin(), v.end(), t, [](double x, const T& e) { return x < e.t; });
  return it == v.begin() ? v.size() : static_cast<std::size_t>(it - v.begin()) - 1;
}

double tilt_cos(const ImuRecord& s) {
  return std::cos(s.roll) * std::cos(s.pitch);
}

// Lateral specific force in the level frame (the body's y turned back by its roll).
double level_lateral(const ImuRecord& s) {
  return std::cos(s.roll) * s.accel[1] - std::sin(s.roll) * s.accel[2];
}

bool inside(const std::vector<std::array<double, 2>>& poly, double x, double y) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0]) in = !in;
  }
  return in;
}
}  // namespace

const char* flag::name(int bit) {
  static const char* const kNames[kCount] = {"rollover",     "airborne",   "held_out",
                                             "few_views",    "no_command", "not_can_mode",
                                             "pose_invalid", "imu_gap",    "discontinuity"};
  return bit >= 0 && bit < kCount ? kNames[bit] : "unknown";
}

SampleBuilder::SampleBuilder(const Recording& rec, const PoseTrack& pose, const LogParser& log,
                             const DatasetConfig& cfg)
    : rec_(rec), pose_(pose), log_(log), cfg_(cfg), camera_(cfg.calibration) {
  imu_t_.reserve(rec.imu.size());
  for (const ImuRecord& s : rec.imu) {
    imu_t_.push_back(s.t);
    gyro_x_.push_back(s.gyro[0]);
    accel_z_.push_back(s.accel[2]);
  }
  if (rec.frame) {
    for (const HeldOutRegion& r : cfg.held_out_regions) {
      std::vector<std::array<double, 2>> poly;
      for (const auto& v : r.lat_lon_deg) {
        const auto e = rec.frame->to_enu({v[0], v[1], rec.frame->origin().height_m});
        poly.push_back({e[0], e[1]});
      }
      regions_enu_.push_back(std::move(poly));
    }
  }
  stats_.view_histogram.assign(static_cast<std::size_t>(cfg.max_views) + 1, 0);
  make_times();
  make_events();
}

void SampleBuilder::make_times() {
  if (rec_.imu.size() < static_cast<std::size_t>(cfg_.imu_window)) return;
  const double t0 = rec_.imu[static_cast<std::size_t>(cfg_.imu_window) - 1].t;
  const double t1 = rec_.imu.back().t - cfg_.horizon_s;
  const double step = 1.0 / cfg_.sample_rate_hz;
  double prev = -1e300;
  for (double g = t0; g <= t1; g += step) {
    // On the tick at g: the latest 0x111 at most one command period before it.
    double t = g;
    const std::size_t c = last_at_or_before(rec_.commands, g);
    if (c < rec_.commands.size() && g - rec_.commands[c].t <= cfg_.command_period_s &&
        rec_.commands[c].t >= t0)
      t = rec_.commands[c].t;
    if (t <= prev) continue;
    times_.push_back(t);
    prev = t;
  }
}

void SampleBuilder::make_events() {
  const double roll_cos = std::cos(cfg_.rollover_tilt_deg * std::numbers::pi / 180.0);
  const double lift_cos = std::cos(cfg_.lift_tilt_deg * std::numbers::pi / 180.0);
  const std::size_t n = rec_.imu.size();
  // Rolled over: tilted beyond rollover_tilt, until upright for upright_settle_s.
  for (std::size_t i = 0; i < n;) {
    if (tilt_cos(rec_.imu[i]) >= roll_cos) {
      ++i;
      continue;
    }
    const double a = rec_.imu[i].t;
    while (i < n && tilt_cos(rec_.imu[i]) < roll_cos)
      ++i;
    const double b = (i < n ? rec_.imu[i].t : rec_.imu.back().t) + cfg_.upright_settle_s;
    if (!rolled_.empty() && a <= rolled_.back().t1)
      rolled_.back().t1 = std::max(rolled_.back().t1, b);
    else
      rolled_.push_back({a, b});
  }
  // Wheels off the ground: tilted beyond what the suspension allows; or a lateral force that
  // unloads the inside wheels (the load transfer reaches the static stability factor), held; or
  // in free fall, held. A wheel hopping for a few milliseconds on rocks is none of these: it is
  // the terrain's bumpiness, not a wheel off the ground, and the IMU cannot tell it anyway.
  const double ff = cfg_.freefall_g * kG, lat = cfg_.lift_lateral_g * kG;
  auto runs = [&](auto pred, double min_s) {
    for (std::size_t i = 0; i < n;) {
      if (!pred(rec_.imu[i])) {
        ++i;
        continue;
      }
      const std::size_t j0 = i;
      while (i < n && pred(rec_.imu[i]))
        ++i;
      const double b = i < n ? rec_.imu[i].t : rec_.imu.back().t;
      if (b - rec_.imu[j0].t >= min_s) lifted_.push_back({rec_.imu[j0].t, b});
    }
  };
  runs([&](const ImuRecord& s) { return tilt_cos(s) < lift_cos; }, 0.0);
  runs([&](const ImuRecord& s) { return std::abs(level_lateral(s)) >= lat; }, cfg_.lift_min_s);
  runs([&](const ImuRecord& s) { return std::hypot(s.accel[0], s.accel[1], s.accel[2]) < ff; },
       cfg_.freefall_min_s);
  std::sort(lifted_.begin(), lifted_.end(),
            [](const Interval& a, const Interval& b) { return a.t0 < b.t0; });
}

bool SampleBuilder::overlaps(const std::vector<Interval>& v, double t0, double t1) const {
  // v sorted by t0; intervals of rolled_ are disjoint, of lifted_ nearly so: scan the few near.
  auto it = std::upper_bound(v.begin(), v.end(), t1,
                             [](double x, const Interval& e) { return x < e.t0; });
  while (it != v.begin()) {
    --it;
    if (it->t1 >= t0) return true;
    if (it->t0 < t0 - 60.0) break;
  }
  return false;
}

bool SampleBuilder::held_out(double x, double y) const {
  if (cfg_.held_out_log) return true;
  for (const auto& poly : regions_enu_) {
    if (inside(poly, x, y)) return true;
  }
  return false;
}

void SampleBuilder::imu_window(double t, Sample& out) {
  const auto w = static_cast<std::size_t>(cfg_.imu_window);
  out.accel.assign(w * 3, 0.0f);
  out.gyro.assign(w * 3, 0.0f);
  const std::size_t last = last_at_or_before(rec_.imu, t);
  if (last == rec_.imu.size() || last + 1 < w) {
    out.flags |= flag::kImuGap;
    return;
  }
  const std::size_t first = last + 1 - w;
  const double period = 1.0 / cfg_.recording.imu_rate_hz;
  bool gap = false;
  for (std::size_t k = 0; k < w; ++k) {
    const ImuRecord& s = rec_.imu[first + k];
    for (int a = 0; a < 3; ++a) {
      out.accel[k * 3 + static_cast<std::size_t>(a)] =
          static_cast<float>(s.accel[static_cast<std::size_t>(a)]);
      out.gyro[k * 3 + static_cast<std::size_t>(a)] =
          static_cast<float>(s.gyro[static_cast<std::size_t>(a)]);
    }
    if (k > 0 && s.t - rec_.imu[first + k - 1].t > 1.5 * period) gap = true;
    if (!s.attitude) gap = true;
  }
  if (gap) out.flags |= flag::kImuGap;
}

void SampleBuilder::commands(double t, Sample& out) {
  const auto& c = rec_.commands;
  const std::size_t k = last_at_or_before(c, t + 1e-9);
  if (k == c.size() || t - c[k].t > cfg_.command_period_s * 1.5) {
    out.flags |= flag::kNoCommand;
    if (k == c.size()) {
      out.command.fill(0.0f);
      return;
    }
  }
  // Newest first; before the first command sent, the oldest known one repeats (FORMAT.md 3.6).
  for (std::size_t j = 0; j < 4; ++j) {
    const std::size_t idx = k >= j ? k - j : 0;
    out.command[2 * j] = static_cast<float>(c[idx].speed);
    out.command[2 * j + 1] = static_cast<float>(c[idx].steer);
  }
  const std::size_t m = last_at_or_before(rec_.modes, t);
  if (m == rec_.modes.size() || rec_.modes[m].mode != bridge::hunter::ControlMode::kCan ||
      t - rec_.modes[m].t > 1.0)
    out.flags |= flag::kNotCanMode;
}

void SampleBuilder::labels(double tau, Sample& out) {
  const double w = cfg_.label_window_s;
  // Sliding: the lateral ground velocity over the pose grid in (tau - w, tau].
  const double h = pose_.dt();
  const int n = std::max(1, static_cast<int>(std::lround(w / h)));
  double sum = 0;
  for (int j = 0; j < n; ++j)
    sum += pose_.at(tau - h * j).v_left();
  out.labels[0] = static_cast<float>(sum / n);
  double r = 0, b = 0;
  const bool ok = features::mean_abs_rate(imu_t_, gyro_x_, tau, w, r) &&
                  features::mean_abs_rate(imu_t_, accel_z_, tau, w, b);
  if (!ok) out.flags |= flag::kImuGap;
  out.labels[1] = static_cast<float>(r);
  out.labels[2] = static_cast<float>(b);
}

const cv::Mat* SampleBuilder::frame(std::size_t i) {
  if (auto it = cache_.find(i); it != cache_.end())
    return it->second.empty() ? nullptr : &it->second;
  cv::Mat out;
  LogEvent ev;
  image_t m;
  std::string why;
  if (log_.event_at(rec_.frames[i].event_offset, ev) &&
      m.decode(ev.data.data(), 0, static_cast<int>(ev.data.size())) ==
          static_cast<int>(ev.data.size())) {
    cv::Mat img;
    if (bridge::camera::decode_image(m.encoding, m.width, m.height, m.data, img, &why)) {
      if (img.type() == CV_8UC1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
      const cv::Size size = camera_.image_size();
      if (img.size() != size)
        cv::resize(img, out, size, 0, 0, cv::INTER_AREA);
      else
        out = img;
      ++stats_.frames_decoded;
    }
  }
  if (out.empty()) ++stats_.frame_errors;
  cache_.emplace(i, out);
  cache_order_.push_back(i);
  while (cache_order_.size() > kCacheFrames) {
    cache_.erase(cache_order_.front());
    cache_order_.pop_front();
  }
  return out.empty() ? nullptr : &cache_.at(i);
}

void SampleBuilder::views(double t, double tau, Sample& out) {
  const auto V = static_cast<std::size_t>(cfg_.max_views);
  out.views = 0;
  out.patches.assign(V * features::kPatchFloats, 0);
  out.view_visible.assign(V, 0.0f);
  out.view_age_s.assign(V, 0.0f);
  out.view_seq.assign(V, -1);
  const Pose pl = pose_.at(tau);
  if (!pl.valid) return;
  // The footprint at t + Δ: centred footprint_centre_x_m ahead of the rear axle, along the
  // heading (features/footprint.hpp, the daemon's perception places it the same way).
  const features::PlanarPose at{pl.x, pl.y, pl.yaw};
  const features::FootprintSpec spec{cfg_.footprint_centre_x_m, cfg_.patch_length_m,
                                     cfg_.patch_width_m};
  struct Candidate {
    std::size_t frame;
    features::Footprint fp;
    features::Attitude att;
  };
  std::vector<Candidate> cand;
  const auto& fr = rec_.frames;
  auto first = std::lower_bound(fr.begin(), fr.end(), t - cfg_.view_history_s,
                                [](const FrameRecord& f, double x) { return f.t < x; });
  for (auto it = first; it != fr.end() && it->t <= t; ++it) {
    const Pose pf = pose_.at(it->t);
    if (!pf.valid || pf.segment != pl.segment) continue;
    const features::Footprint fp = features::footprint_in_frame({pf.x, pf.y, pf.yaw}, at, spec);
    if (!features::within_view_range(fp, cfg_.calibration, cfg_.max_view_distance_m)) continue;
    const features::Attitude att =
        cfg_.level_views ? features::Attitude{} : features::Attitude{pf.roll, pf.pitch};
    if (!features::estimate_visible_enough(camera_, att, fp, cfg_.min_visible)) continue;
    cand.push_back({static_cast<std::size_t>(it - fr.begin()), fp, att});
  }
  // As different viewpoints as the candidates allow: spread evenly over them in time (the oldest
  // and the newest first), then the rest, newest first, to replace one that fails the full test.
  std::vector<std::size_t> order;
  const std::size_t n = cand.size();
  if (n <= V) {
    for (std::size_t i = n; i-- > 0;)
      order.push_back(i);
  } else {
    std::vector<bool> used(n, false);
    for (std::size_t j = 0; j < V; ++j) {
      const std::size_t i = (n - 1) - (j * (n - 1) + (V - 1) / 2) / (V - 1);
      if (!used[i]) order.push_back(i);
      used[i] = true;
    }
    for (std::size_t i = n; i-- > 0;)
      if (!used[i]) order.push_back(i);
  }
  features::PatchMap map;
  for (std::size_t i : order) {
    if (static_cast<std::size_t>(out.views) == V) break;
    const Candidate& c = cand[i];
    if (!features::build_visible_enough(camera_, c.att, c.fp, cfg_.min_visible, map)) continue;
    const cv::Mat* img = frame(c.frame);
    if (img == nullptr) continue;
    const auto v = static_cast<std::size_t>(out.views);
    map.cut(*img, out.patches.data() + v * features::kPatchFloats);
    out.view_visible[v] = map.visible();
    out.view_age_s[v] = static_cast<float>(t - fr[c.frame].t);
    out.view_seq[v] = fr[c.frame].seq;
    ++out.views;
  }
}

void SampleBuilder::build(std::size_t i, Sample& out) {
  const double t = times_[i];
  const double tau = t + cfg_.horizon_s;
  out = Sample{};
  out.t = t;
  out.index = static_cast<std::int64_t>(i);
  imu_window(t, out);
  commands(t, out);
  labels(tau, out);
  views(t, tau, out);
  const Pose p = pose_.at(t), pl = pose_.at(tau);
  out.velocity = {static_cast<float>(p.v_forward()), static_cast<float>(p.v_left())};
  out.pose_t = {p.x, p.y, p.yaw, p.roll, p.pitch};
  out.pose_label = {pl.x, pl.y, pl.yaw, pl.roll, pl.pitch};
  const double window_s = cfg_.imu_window / cfg_.recording.imu_rate_hz;
  if (!p.valid || !pl.valid) out.flags |= flag::kPoseInvalid;
  if (pose_.at(std::max(t - window_s, pose_.t0())).segment != pl.segment)
    out.flags |= flag::kDiscontinuity;
  if (overlaps(rolled_, t - window_s, tau)) out.flags |= flag::kRollover;
  if (overlaps(lifted_, t, tau)) out.flags |= flag::kAirborne;
  if (out.views < cfg_.min_views) out.flags |= flag::kFewViews;
  const double fx = pl.x + std::cos(pl.yaw) * cfg_.footprint_centre_x_m;
  const double fy = pl.y + std::sin(pl.yaw) * cfg_.footprint_centre_x_m;
  if (held_out(fx, fy)) out.flags |= flag::kHeldOut;
  for (int b = 0; b < flag::kCount; ++b)
    stats_.flag_counts[static_cast<std::size_t>(b)] += (out.flags >> b) & 1u;
  ++stats_.view_histogram[static_cast<std::size_t>(out.views)];
}

}  // namespace cahsor::dataset
