#pragma once
// Everything the threads share, allocated once before any thread starts (daemon/README.md):
// latest-value mailboxes into the control thread, SPSC rings from every thread to telemetry.
// One writer per mailbox and per ring (the owning thread named in the comment).

#include <atomic>
#include <cstdint>

#include "cahsor/bridge/can/can_frame.hpp"
#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/daemon/filter_decision.hpp"
#include "cahsor/daemon/health.hpp"
#include "cahsor/daemon/inputs.hpp"
#include "cahsor/daemon/mailbox.hpp"
#include "cahsor/daemon/planner/course_request.hpp"
#include "cahsor/daemon/spsc_ring.hpp"
#include "cahsor/daemon/supervisor.hpp"
#include "cahsor/daemon/topics.hpp"

namespace cahsor::daemon {

struct StampedFrame {
  MonoTime t{};
  bridge::CanFrame frame{};
};

// One control tick, everything telemetry publishes about it.
struct TickRecord {
  MonoTime t{};
  std::uint64_t tick = 0;
  TickResult result{};
  HumanCommand human{};
  VehicleFeedback vehicle{};
  MonoTime state_since{};
  std::uint64_t transitions = 0;
  State previous_state = State::kBoot;
  bool can_enabled = false;
  bool motion_sent = false;  // the 0x111 left (send() == Ok)
  Reason tx_refused{};       // a frame of this tick the final check refused, or None
  FilterDecision filter{};   // the shared-control filter's decision (outcome kNotRun: none)
};

// Raw serial bytes for the *_RAW channels.
struct SerialChunk {
  static constexpr std::size_t kMax = 256;
  MonoTime t{};
  std::uint64_t offset = 0;
  std::uint16_t size = 0;
  std::uint8_t bytes[kMax] = {};
};

// One patch set the perception thread published (perception_t).
struct PerceptionRecord {
  MonoTime t{};
  std::uint64_t seq = 0;
  std::uint64_t frame_seq = 0;
  MonoTime frame_stamp{};
  std::int64_t sender_t_ns = 0;
  std::uint64_t frames_skipped = 0;
  std::int32_t extract_us = 0;
  std::int16_t rows = 0, cols = 0;
  float grid_visible_mean = 0.0f;
  float vehicle_visible = 0.0f;
  float vehicle_mean_rgb[3] = {};
};

// Why ψVS was or was not renewed at a step.
enum class VsStatus : std::int8_t {
  kRenewed = 0,
  kNoFrame = 1,     // no new camera frame this step
  kNoVehicle = 2,   // no fresh motion feedback: no odometry, no prediction
  kNotVisible = 3,  // no frame of the history sees enough of the footprint
  kModelError = 4,  // the encoder refused its input (non-finite speed)
};
const char* to_string(VsStatus s);

// One step of perception's representation (representation.hpp), what telemetry publishes
// (representation_t).
struct RepresentationRecord {
  MonoTime t{};
  std::uint64_t seq = 0;  // representations published
  MonoTime vs_t{}, vs_stamp{}, i_stamp{};
  std::uint64_t vs_frame_seq = 0;
  float predict_ahead_s = 0.0f;
  float patch_visible = 0.0f;
  bool vs_attitude_level = false;  // ψVS's patch cut at the body level (the IMU was lost)
  float speed_vx = 0.0f, speed_vy = 0.0f;
  float novelty_vs = 0.0f, novelty_i = 0.0f, novelty_vsi = 0.0f;
  VsStatus vs_status = VsStatus::kNoFrame;
  bool vs_renewed = false, i_renewed = false;
  std::int16_t frames_tried = 0;  // history frames whose footprint was tested
  std::int16_t maps_built = 0;    // full 64 x 64 tap maps built (features::PatchMap::build)
  std::int32_t patch_us = 0;      // placing, selecting, building taps and cutting the patch
  std::int32_t vs_us = 0, i_us = 0, novelty_us = 0;
  std::int32_t compute_us = 0;  // the whole step
};

// An operator's fault-clear request (CAHSOR_FAULT_CLEAR on LCM, or the RC gesture); each write
// is one request (the mailbox version counts them).
struct FaultClearRequest {
  MonoTime t{};
  std::int64_t seq = 0;
};

struct Channels {
  // ---- into the control thread ----
  Mailbox<HumanCommand> human;               // writer: the human source's thread (CAN rx for RC)
  Mailbox<VehicleFeedback> vehicle;          // writer: CAN rx
  std::atomic<std::int64_t> imu_t_ns{0};     // writer: IMU thread (last sample reception)
  std::atomic<std::int64_t> gps_t_ns{0};     // writer: GPS thread
  Mailbox<bridge::gps::GnssFix> gps_fix;     // writer: GPS thread (every solution; for pose)
  std::atomic<std::int64_t> camera_t_ns{0};  // writer: camera thread
  std::atomic<std::int64_t> camera_changed_t_ns{0};  // writer: camera thread (image not a repeat)
  std::atomic<std::uint32_t> stalled{0};             // writer: supervisor thread
  std::atomic<bool> shutdown{false};                 // writer: main
  Mailbox<FaultClearRequest> fault_clear_lcm;        // writer: fault-clear receiver (LCM)
  Mailbox<FaultClearRequest> fault_clear_rc;         // writer: CAN rx (RC switch gesture)

  // ---- the learned parts (topics.hpp) ----
  Mailbox<ImuWindow> imu_window;                   // writer: IMU thread
  Mailbox<PoseEstimate> pose;                      // writer: the pose estimator
  Mailbox<RepresentationTopic> representation;     // writer: perception
  Mailbox<PlanCommand> plan;                       // writer: the planner
  Mailbox<planner::CourseRequest> course_request;  // writer: the LCM course receiver

  // ---- published by the control thread for the supervisor thread (STATUS=) ----
  std::atomic<std::int8_t> state{0};
  std::atomic<std::uint64_t> ticks{0};
  // ---- for main, during shutdown: the controlled stop is done (zero command at standstill) ----
  std::atomic<bool> safe_to_exit{false};

  // ---- to telemetry ----
  Mailbox<bridge::CanPortCounters> can_port;       // writer: CAN rx (its port's counters)
  SpscRing<TickRecord, 64> ticks_ring;             // writer: control
  SpscRing<StampedFrame, 256> can_tx;              // writer: control
  SpscRing<StampedFrame, 1024> can_rx;             // writer: CAN rx
  SpscRing<HumanCommand, 256> human_ring;          // writer: the human source's thread
  SpscRing<bridge::imu::ImuSample, 512> imu_ring;  // writer: IMU
  SpscRing<SerialChunk, 256> imu_raw;              // writer: IMU
  SpscRing<bridge::gps::GnssFix, 64> gps_ring;     // writer: GPS
  SpscRing<SerialChunk, 128> gps_raw;              // writer: GPS
  SpscRing<PerceptionRecord, 64> perception_ring;  // writer: perception

  // ---- to telemetry, from the learned parts ----
  SpscRing<RepresentationRecord, 64> representation_ring;  // writer: perception

  HealthRegistry health;
};

}  // namespace cahsor::daemon
