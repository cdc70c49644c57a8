#include "cahsor/daemon/representation.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include "cahsor/daemon/imu_window.hpp"

namespace cahsor::daemon {

namespace {

constexpr int kRep = models::kRep;
// Without camera frames ψI is renewed at this period (with them: at every frame).
constexpr Duration kInertiaPeriod = std::chrono::milliseconds{100};

double seconds(Duration d) {
  return std::chrono::duration<double>(d).count();
}
Duration from_seconds(double s) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}
std::int32_t micros(Duration d) {
  return static_cast<std::int32_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(d).count());
}

template <std::size_t N>
bool finite(const float (&rows)[N][3]) {
  for (const auto& r : rows)
    for (float v : r)
      if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

MonoTime capture_time(const CameraImage& frame) {
  if (frame.sender_t_ns <= 0) return frame.stamp;
  const MonoTime sent = from_ns(frame.sender_t_ns);
  return sent <= frame.stamp && frame.stamp - sent <= std::chrono::seconds{1} ? sent : frame.stamp;
}

const char* to_string(VsStatus s) {
  switch (s) {
    case VsStatus::kRenewed:
      return "renewed";
    case VsStatus::kNoFrame:
      return "no new frame";
    case VsStatus::kNoVehicle:
      return "no motion feedback";
    case VsStatus::kNotVisible:
      return "no frame sees the footprint";
    case VsStatus::kModelError:
      return "encoder input refused";
  }
  return "unknown";
}

representation_t to_lcm(const RepresentationRecord& r) {
  auto ns = [](MonoTime t) { return t == MonoTime{} ? std::int64_t{0} : to_ns(t); };
  representation_t m{};
  m.t_ns = ns(r.t);
  m.seq = static_cast<std::int64_t>(r.seq);
  m.vs_t_ns = ns(r.vs_t);
  m.vs_frame_t_ns = ns(r.vs_stamp);
  m.vs_frame_seq = static_cast<std::int64_t>(r.vs_frame_seq);
  m.i_t_ns = ns(r.i_stamp);
  m.predict_ahead_s = r.predict_ahead_s;
  m.patch_visible = r.patch_visible;
  m.vs_attitude_level = r.vs_attitude_level;
  m.speed_vx = r.speed_vx;
  m.speed_vy = r.speed_vy;
  m.novelty_vs = r.novelty_vs;
  m.novelty_i = r.novelty_i;
  m.novelty_vsi = r.novelty_vsi;
  m.vs_status = static_cast<std::int8_t>(r.vs_status);
  m.vs_renewed = r.vs_renewed;
  m.i_renewed = r.i_renewed;
  m.frames_tried = r.frames_tried;
  m.maps_built = r.maps_built;
  m.patch_us = r.patch_us;
  m.vs_us = r.vs_us;
  m.i_us = r.i_us;
  m.novelty_us = r.novelty_us;
  m.compute_us = r.compute_us;
  return m;
}

// ------------------------------------------------------------------ Odometry
Odometry::Odometry(const VehicleGeometryConfig& geometry, Duration feedback_timeout)
    : geometry_(geometry), timeout_(feedback_timeout) {}

void Odometry::update(const VehicleFeedback& fb, MonoTime now) {
  const bool fresh =
      fb.motion_t != MonoTime{} && now >= fb.motion_t && now - fb.motion_t <= timeout_;
  if (!fresh) {
    valid_ = false;
    return;
  }
  if (!valid_) {
    // A new segment: nothing before it is related to what follows.
    valid_ = true;
    ++segment_;
    pose_ = {};
  } else if (now > t_) {
    // The last reading held over [t_, now] (zero-order hold, as 0x221 arrives every 20 ms).
    pose_ = features::ackermann_advance(pose_, v_, steer_, seconds(now - t_), geometry_.wheelbase_m,
                                        geometry_.track_m);
  }
  t_ = std::max(t_, now);
  v_ = fb.linear_velocity_mps;
  steer_ = fb.steering_angle_rad;
}

features::PlanarPose Odometry::at(MonoTime t) const {
  return features::ackermann_advance(pose_, v_, steer_, seconds(t - t_), geometry_.wheelbase_m,
                                     geometry_.track_m);
}

// ------------------------------------------------------------------ FrameHistory
FrameHistory::FrameHistory(int capacity, cv::Size size, Duration spacing)
    : slots_(static_cast<std::size_t>(std::max(capacity, 1))), spacing_(spacing) {
  for (HistoryFrame& f : slots_)
    f.bgr.create(size, CV_8UC3);
}

HistoryFrame& FrameHistory::next(MonoTime capture) {
  const int cap = static_cast<int>(slots_.size());
  replace_ = size_ >= 2 && capture - newest(1).capture < spacing_;
  return slots_[static_cast<std::size_t>(replace_ ? head_ : (head_ + 1) % cap)];
}

void FrameHistory::commit() {
  if (replace_) return;
  const int cap = static_cast<int>(slots_.size());
  head_ = (head_ + 1) % cap;
  size_ = std::min(size_ + 1, cap);
}

const HistoryFrame& FrameHistory::newest(int i) const {
  const int cap = static_cast<int>(slots_.size());
  return slots_[static_cast<std::size_t>(((head_ - i) % cap + cap) % cap)];
}

// ------------------------------------------------------------------ RepresentationEstimator
RepresentationEstimator::RepresentationEstimator(const DaemonConfig& cfg,
                                                 const models::Model& model, Channels& ch,
                                                 const Clock& clock)
    : cfg_(cfg.perception),
      feedback_timeout_(cfg.supervisor.motion_feedback_timeout),
      imu_timeout_(cfg.supervisor.imu.timeout),
      model_(&model),
      engine_(model),
      ws_(model, 1),
      ch_(ch),
      clock_(clock),
      camera_(to_calibration(cfg.camera.calibration)),
      spec_{cfg.perception.footprint_centre_x_m, cfg.perception.patch_length_m,
            cfg.perception.patch_width_m},
      odom_(cfg.geometry, cfg.supervisor.motion_feedback_timeout),
      history_(cfg.perception.history_frames, camera_.image_size(),
               from_seconds(cfg.perception.history_s / std::max(cfg.perception.history_frames, 1))),
      patch_(static_cast<std::size_t>(kPatchFloats), 0.0f),
      patch_bytes_(static_cast<std::size_t>(kPatchFloats), 0) {
  rep_.predict_ahead_s = static_cast<float>(cfg_.predict_ahead_s);
}

RepresentationEstimator::RepresentationEstimator(const DaemonConfig& cfg,
                                                 const std::string& weights_path, Channels& ch,
                                                 const Clock& clock)
    : RepresentationEstimator(
          cfg, std::make_unique<const models::Model>(models::Model::load(weights_path)), ch,
          clock) {}

RepresentationEstimator::RepresentationEstimator(const DaemonConfig& cfg,
                                                 std::unique_ptr<const models::Model> owned,
                                                 Channels& ch, const Clock& clock)
    : RepresentationEstimator(cfg, *owned, ch, clock) {
  owned_ = std::move(owned);
}

void RepresentationEstimator::remember(const CameraImage& frame, MonoTime now) {
  const MonoTime cap = capture_time(frame);
  if (frame.bgr.size() != camera_.image_size() || frame.bgr.type() != CV_8UC3) return;
  if (history_.size() > 0 && cap <= history_.newest(0).capture) return;  // not newer
  HistoryFrame& h = history_.next(cap);
  frame.bgr.copyTo(h.bgr);  // same size and type: no allocation
  h.capture = cap;
  h.seq = frame.seq;
  h.segment = odom_.valid() ? odom_.segment() : 0;  // 0: no odometry, never a candidate
  h.pose = odom_.at(std::min(cap, now));
  h.attitude_valid = attitude_at(imu_, cap, h.attitude);
  h.attitude_level = !h.attitude_valid && imu_lost_at(cap);
  if (!h.attitude_valid) h.attitude = {};
  history_.commit();
}

bool RepresentationEstimator::imu_lost_at(MonoTime capture) const {
  return imu_.count <= 0 || (capture > imu_.stamp && capture - imu_.stamp > imu_timeout_);
}

bool RepresentationEstimator::describe(std::uint64_t frame_seq, PatchSet& out) const {
  if (history_.size() == 0 || history_.newest(0).seq != frame_seq) return false;
  const HistoryFrame& h = history_.newest(0);
  out.capture = h.capture;
  out.attitude = h.attitude;
  out.attitude_valid = h.attitude_valid;
  out.odom_pose = h.pose;
  out.odom_segment = h.segment;
  return true;
}

void RepresentationEstimator::speed_input(MonoTime now, float& vx, float& vy) {
  // The pose estimate's body-frame ground velocity when it is valid and fresh; else the wheels'
  // speed with no side slip (what Ackermann odometry knows).
  if (ch_.pose.read(pose_) != 0 && pose_.valid && now >= pose_.stamp &&
      now - pose_.stamp <= feedback_timeout_) {
    vx = static_cast<float>(pose_.vx_mps);
    vy = static_cast<float>(pose_.vy_mps);
    return;
  }
  vx = static_cast<float>(odom_.speed());
  vy = 0.0f;
}

VsStatus RepresentationEstimator::renew_vs(MonoTime now) {
  if (!odom_.valid()) return VsStatus::kNoVehicle;
  const MonoTime t0 = clock_.now();
  const features::PlanarPose at = odom_.at(now + from_seconds(cfg_.predict_ahead_s));
  const MonoTime oldest = now - from_seconds(cfg_.history_s);
  const HistoryFrame* chosen = nullptr;
  for (int i = 0; i < history_.size() && chosen == nullptr; ++i) {
    const HistoryFrame& h = history_.newest(i);
    if (h.capture < oldest) break;  // the rest are older still
    if (h.segment != odom_.segment() || !(h.attitude_valid || h.attitude_level)) continue;
    ++rec_.frames_tried;
    const features::Footprint fp = features::footprint_in_frame(h.pose, at, spec_);
    if (!features::within_view_range(fp, camera_.calibration(), cfg_.max_view_distance_m)) continue;
    if (!features::estimate_visible_enough(camera_, h.attitude, fp, cfg_.min_visible)) continue;
    ++rec_.maps_built;
    if (!features::build_visible_enough(camera_, h.attitude, fp, cfg_.min_visible, map_)) continue;
    chosen = &h;
    footprint_ = fp;
  }
  if (chosen == nullptr) return VsStatus::kNotVisible;
  // As the dataset stores and the trainer reads it (tensors.py patch_batch): bytes, then ÷ 255
  // in float.
  map_.cut(chosen->bgr, patch_bytes_.data());
  for (std::size_t i = 0; i < patch_.size(); ++i)
    patch_[i] = static_cast<float>(patch_bytes_[i]) / 255.0f;
  const MonoTime t1 = clock_.now();
  rec_.patch_us = micros(t1 - t0);

  float speed[2];
  speed_input(now, speed[0], speed[1]);
  if (!std::isfinite(speed[0]) || !std::isfinite(speed[1])) return VsStatus::kModelError;
  try {
    model_->vs(patch_.data(), speed, 1, rep_.psi, ws_);
  } catch (const std::exception&) {
    // Not expected (the inputs are checked, the workspace sized at start): counted, not fatal.
    return VsStatus::kModelError;
  }
  rec_.vs_us = micros(clock_.now() - t1);
  rep_.vs_stamp = chosen->capture;
  rep_.vs_t = now;
  rep_.patch_visible = map_.visible();
  rep_.vs_attitude_level = chosen->attitude_level;
  rep_.speed_vx = speed[0];
  rep_.speed_vy = speed[1];
  vs_frame_seq_ = chosen->seq;
  return VsStatus::kRenewed;
}

bool RepresentationEstimator::renew_i(MonoTime now, bool new_frame) {
  if (imu_.count < models::kImuWindow || imu_.seq == i_window_seq_) return false;
  if (now < imu_.stamp || now - imu_.stamp > imu_timeout_) return false;  // the IMU is stale
  if (!new_frame && last_i_ != MonoTime{} && now - last_i_ < kInertiaPeriod) return false;
  if (!finite(imu_.accel_mps2) || !finite(imu_.gyro_rads)) return false;
  const MonoTime t0 = clock_.now();
  try {
    model_->inertia(&imu_.accel_mps2[0][0], &imu_.gyro_rads[0][0], 1, rep_.psi + kRep, ws_);
  } catch (const std::exception&) {
    return false;  // as in renew_vs: not expected
  }
  rec_.i_us = micros(clock_.now() - t0);
  rep_.i_stamp = imu_.stamp;
  i_window_seq_ = imu_.seq;
  last_i_ = now;
  return true;
}

const RepresentationRecord& RepresentationEstimator::step(const CameraImage* frame, MonoTime now) {
  const MonoTime t0 = clock_.now();
  const std::uint64_t seq = rec_.seq;
  rec_ = RepresentationRecord{};
  rec_.seq = seq;
  rec_.t = now;
  if (ch_.vehicle.read(vehicle_) != 0) odom_.update(vehicle_, now);
  ch_.imu_window.read(imu_);

  rec_.vs_status = VsStatus::kNoFrame;
  if (frame != nullptr) {
    remember(*frame, now);
    rec_.vs_status = renew_vs(now);
  }
  rec_.vs_renewed = rec_.vs_status == VsStatus::kRenewed;
  rec_.i_renewed = renew_i(now, frame != nullptr);

  if (rec_.vs_renewed || rec_.i_renewed) {
    const MonoTime t1 = clock_.now();
    const bool vs = rep_.vs_stamp != MonoTime{}, i = rep_.i_stamp != MonoTime{};
    if (vs && rec_.vs_renewed) engine_.novelty(models::HeadSet::kVs, rep_.psi, rep_.novelty_vs);
    if (i && rec_.i_renewed) engine_.novelty(models::HeadSet::kI, rep_.psi + kRep, rep_.novelty_i);
    if (vs && i) engine_.novelty(models::HeadSet::kVsi, rep_.psi, rep_.novelty_vsi);
    rec_.novelty_us = micros(clock_.now() - t1);
    rep_.seq = ++rec_.seq;
    ch_.representation.write(rep_);
  }
  rec_.vs_t = rep_.vs_t;
  rec_.vs_frame_seq = vs_frame_seq_;
  rec_.vs_stamp = rep_.vs_stamp;
  rec_.i_stamp = rep_.i_stamp;
  rec_.predict_ahead_s = rep_.predict_ahead_s;
  rec_.patch_visible = rep_.patch_visible;
  rec_.vs_attitude_level = rep_.vs_attitude_level;
  rec_.speed_vx = rep_.speed_vx;
  rec_.speed_vy = rep_.speed_vy;
  rec_.novelty_vs = rep_.novelty_vs;
  rec_.novelty_i = rep_.novelty_i;
  rec_.novelty_vsi = rep_.novelty_vsi;
  rec_.compute_us = micros(clock_.now() - t0);
  if (frame != nullptr || rec_.i_renewed) ch_.representation_ring.try_push(rec_);
  return rec_;
}

}  // namespace cahsor::daemon
