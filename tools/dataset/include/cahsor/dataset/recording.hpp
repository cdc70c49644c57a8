#pragma once
// One log decoded into time-ordered sensor streams, from the raw channels only and with the
// bridge's own parsers, exactly as the daemon decodes them live:
//   CAHSOR_CAN_RX / CAHSOR_CAN_TX (can_frame_batch_t) -> HunterCodec: 0x221 wheel speed and
//     steering, 0x211 control mode; 0x111 motion commands sent
//   CAHSOR_IMU_RAW (serial_chunk_t) -> WitMotionParser -> ImuAssembler -> Mounting (vehicle frame)
//   CAHSOR_GPS_RAW (serial_chunk_t) -> GnssDecoder (UBX NAV-PVT, else NMEA)
//   CAHSOR_CAMERA (image_t) -> an index of frames (decoded later, on demand)
// Every other channel, the decoded ones and CAHSOR_SIM_TRUTH included, is never read.
//
// Times are seconds of CLOCK_MONOTONIC (the messages' t_ns: reception on the recording host).
// Two corrections a log needs before its streams line up:
//   - IMU samples arrive in serial reads that may carry several samples; the reception times are
//     regularised onto the sensor's own clock (a constant period per unbroken run, placed at the
//     lower envelope of the reception times: a sample can arrive late, never early).
//   - A GNSS solution is received `gps_latency_s` after its epoch; the epoch's monotonic time is
//     the receiver's GPS time (iTOW / UTC) mapped through the lower envelope of reception minus
//     GPS time, minus that latency: serial jitter and clock drift between the two are removed.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/dataset/lcm_log.hpp"

namespace cahsor::dataset {

struct ImuRecord {
  double t = 0;                   // regularised sample time
  double rx_t = 0;                // reception time as recorded
  std::array<double, 3> accel{};  // m/s², vehicle frame
  std::array<double, 3> gyro{};   // rad/s, vehicle frame
  double roll = 0, pitch = 0;     // rad, the IMU's attitude of the vehicle frame
  bool attitude = false;          // roll/pitch came with the sample (0x53 or 0x59)
};

struct GpsRecord {
  double rx_t = 0;  // reception of the frame that completed the solution
  double t = 0;     // the solution's epoch on the monotonic clock
  bridge::gps::FixStatus status = bridge::gps::FixStatus::kInvalid;
  bool position_valid = false;
  bridge::gps::Geodetic geodetic{};
  std::array<double, 3> enu{};  // in Recording::frame
  double h_acc_m = 0;           // 0: not reported
  bool velocity_valid = false;
  std::array<double, 3> vel_enu{};  // m/s
  std::uint64_t event_offset = 0;
};

struct WheelRecord {  // 0x221
  double t = 0;
  double speed = 0;  // m/s, rear-wheel speed, + forward
  double steer = 0;  // rad, inner front wheel, + left
};

struct CommandRecord {  // 0x111 as sent
  double t = 0;
  double speed = 0, steer = 0;
};

struct ModeRecord {  // 0x211
  double t = 0;
  bridge::hunter::ControlMode mode = bridge::hunter::ControlMode::kStandby;
};

struct FrameRecord {  // one image_t on CAHSOR_CAMERA
  double t = 0;
  std::int64_t seq = 0;
  int width = 0, height = 0;
  std::int8_t encoding = 0;
  std::uint64_t event_offset = 0;  // re-read with LogParser::event_at
};

struct RecordingOptions {
  bridge::imu::MountingConfig imu_mounting{};
  double imu_rate_hz = 200.0;     // the IMU's output rate (the period a run is regularised to)
  double gps_latency_s = 0.05;    // reception minus solution epoch
  double camera_latency_s = 0.0;  // reception minus exposure
  double stream_gap_s = 0.5;      // raw bytes missing this long: the parser starts afresh
  // The local ENU frame's origin; unset: the first valid GNSS position.
  std::optional<bridge::gps::Geodetic> origin;
};

struct ChannelCount {
  std::string channel;
  std::uint64_t events = 0;
};

struct Recording {
  std::string path;
  std::uint64_t bytes = 0;
  std::vector<ImuRecord> imu;
  std::vector<GpsRecord> gps;
  std::vector<WheelRecord> wheel;
  std::vector<CommandRecord> commands;
  std::vector<ModeRecord> modes;
  std::vector<FrameRecord> frames;
  std::optional<bridge::gps::LocalEnuFrame> frame;  // ENU origin (none: no valid position)
  std::vector<ChannelCount> channels;               // every channel seen, in first-seen order
  // Damage to the log itself (framing, undecodable messages): reported as errors.
  std::vector<LogError> errors;
  // Damage the parsers recovered from (bad checksums, bytes between packets, missing raw bytes),
  // first few with their log offsets, and the totals.
  std::vector<LogError> warnings;
  std::uint64_t imu_skipped_bytes = 0, gps_skipped_bytes = 0, raw_gaps = 0, can_bad_frames = 0;
};

// Reads the whole log. Never throws for damage inside the log (it lands in errors/warnings).
Recording read_recording(LogParser& log, const RecordingOptions& options);

// The raw channels the builder decodes (and the only ones it reads).
inline constexpr const char* kChannelCanRx = "CAHSOR_CAN_RX";
inline constexpr const char* kChannelCanTx = "CAHSOR_CAN_TX";
inline constexpr const char* kChannelImuRaw = "CAHSOR_IMU_RAW";
inline constexpr const char* kChannelGpsRaw = "CAHSOR_GPS_RAW";
inline constexpr const char* kChannelCamera = "CAHSOR_CAMERA";

// Regularises reception times of a fixed-rate stream (see above): returns the sample times. A
// silence longer than gap_factor periods (a reopened device) starts a new run. Exposed for tests.
std::vector<double> regularise_times(const std::vector<double>& rx, double nominal_period,
                                     double gap_factor = 20.0);

}  // namespace cahsor::dataset
