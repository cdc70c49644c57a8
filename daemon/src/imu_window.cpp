#include "cahsor/daemon/imu_window.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace cahsor::daemon {

namespace {
constexpr int kN = models::kImuWindow;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <typename Row>
void shift_one(Row (&rows)[kN]) {
  std::memmove(&rows[0], &rows[1], sizeof(Row) * (kN - 1));
}
}  // namespace

ImuWindowWriter::ImuWindowWriter(Mailbox<ImuWindow>& out, Duration max_gap)
    : out_(out), max_gap_(max_gap) {}

void ImuWindowWriter::restart() {
  if (w_.count > 0) ++w_.resets;
  w_.count = 0;
}

void ImuWindowWriter::push(const bridge::imu::ImuSample& s) {
  namespace field = bridge::imu::field;
  constexpr std::uint32_t kInertial = field::kAccel | field::kGyro;
  if ((s.present & kInertial) != kInertial) return;
  if (w_.count > 0 && s.rx_time - w_.t[w_.count - 1] > max_gap_) restart();
  if (w_.count == kN) {
    shift_one(w_.accel_mps2);
    shift_one(w_.gyro_rads);
    shift_one(w_.t);
    shift_one(w_.attitude_rad);
    --w_.count;
  }
  const int i = w_.count++;
  for (std::size_t a = 0; a < 3; ++a) {
    w_.accel_mps2[i][a] = static_cast<float>(s.accel_mps2[a]);
    w_.gyro_rads[i][a] = static_cast<float>(s.gyro_rads[a]);
  }
  w_.t[i] = s.rx_time;
  const bool attitude = (s.present & (field::kAttitude | field::kQuaternion)) != 0;
  w_.attitude_rad[i][0] = attitude ? s.roll_rad : kNaN;
  w_.attitude_rad[i][1] = attitude ? s.pitch_rad : kNaN;
  if (attitude) {
    w_.roll_rad = static_cast<float>(s.roll_rad);
    w_.pitch_rad = static_cast<float>(s.pitch_rad);
  }
  w_.stamp = s.rx_time;
  w_.seq = s.seq;
  out_.write(w_);
}

bool attitude_at(const ImuWindow& w, MonoTime t, features::Attitude& out,
                 Duration max_extrapolation) {
  if (w.count <= 0 || t < w.t[0]) return false;
  const int n = w.count;
  auto valid = [&](int i) {
    return !std::isnan(w.attitude_rad[i][0]) && !std::isnan(w.attitude_rad[i][1]);
  };
  if (t >= w.t[n - 1]) {
    if (t - w.t[n - 1] > max_extrapolation || !valid(n - 1)) return false;
    out = {w.attitude_rad[n - 1][0], w.attitude_rad[n - 1][1]};
    return true;
  }
  // First sample after t (t[0] <= t < t[n-1], so 1 <= hi <= n-1).
  const int hi = static_cast<int>(std::upper_bound(w.t, w.t + n, t) - w.t);
  const int lo = hi - 1;
  if (!valid(lo) || !valid(hi)) return false;
  const double span = std::chrono::duration<double>(w.t[hi] - w.t[lo]).count();
  const double a = span > 0 ? std::chrono::duration<double>(t - w.t[lo]).count() / span : 0.0;
  out.roll_rad = w.attitude_rad[lo][0] + a * (w.attitude_rad[hi][0] - w.attitude_rad[lo][0]);
  out.pitch_rad = w.attitude_rad[lo][1] + a * (w.attitude_rad[hi][1] - w.attitude_rad[lo][1]);
  return true;
}

}  // namespace cahsor::daemon
