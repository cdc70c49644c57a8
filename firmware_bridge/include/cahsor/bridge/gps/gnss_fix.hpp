#pragma once
// GnssFix: what the daemon consumes from the GPS-RTK receiver, from UBX NAV-PVT (+ NAV-RELPOSNED)
// or NMEA GGA/RMC/VTG/GST. Heading of MOTION (course over ground, from velocity) and heading of
// the VEHICLE (where it points: NAV-PVT headVeh or a moving-base NAV-RELPOSNED) are distinct
// fields: the original CAHSOR code confused them. Angles are NED headings in radians
// (0 = north, clockwise); ENU yaw = pi/2 - heading (see local_frame.hpp).
// Trivially copyable (fits a seqlock mailbox).

#include <array>
#include <cstdint>
#include <numbers>
#include <optional>
#include <type_traits>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/gps/gnss_framer.hpp"
#include "cahsor/bridge/gps/nmea.hpp"
#include "cahsor/bridge/gps/ubx.hpp"

namespace cahsor::bridge::gps {

inline constexpr double kDegToRad = std::numbers::pi / 180.0;

enum class FixType : std::uint8_t {  // NAV-PVT fixType
  kNone = 0,
  kDeadReckoning = 1,
  k2D = 2,
  k3D = 3,
  kGnssDeadReckoning = 4,
  kTimeOnly = 5,
};
enum class FixStatus : std::uint8_t {  // the solution's quality, for policy
  kInvalid = 0,                        // no usable position
  kAutonomous = 1,                     // standalone GNSS
  kDgnss = 2,                          // differential (code) / SBAS
  kRtkFloat = 3,
  kRtkFixed = 4,
  kDeadReckoning = 5,
  kTimeOnly = 6,  // surveyed/time mode: position is not a live solution
};
const char* to_string(FixType t);
const char* to_string(FixStatus s);

enum class FixSource : std::uint8_t { kUbxNavPvt, kNmea };

struct GnssFix {
  MonoTime rx_time{};  // reception of the frame that completed this fix
  FixSource source = FixSource::kUbxNavPvt;
  FixType fix_type = FixType::kNone;
  FixStatus status = FixStatus::kInvalid;
  bool position_valid = false;  // UBX: gnssFixOK && fixType in {2,3,4} && !invalidLlh; NMEA: a
                                // live GNSS fix (not dead reckoning, quality 6 / mode E)

  bool itow_valid = false;
  std::uint32_t itow_ms = 0;  // GPS time of week (UBX)
  // UTC: date_valid/time_valid from the receiver's flags (NMEA: RMC date, any time field).
  bool date_valid = false, time_valid = false;
  int year = 0, month = 0, day = 0, hour = 0, minute = 0;
  double second = 0;  // incl. fraction (NAV-PVT nano; may be slightly negative)

  double lat_deg = 0, lon_deg = 0;
  bool height_valid = false;
  double height_ellipsoid_m = 0, height_msl_m = 0;
  bool h_acc_valid = false, v_acc_valid = false;
  double h_acc_m = 0, v_acc_m = 0;  // UBX hAcc/vAcc; NMEA: GST hypot(stdLat, stdLon), stdAlt
  int num_sv = 0;
  double pdop = 0, hdop = 0;     // 0 when not reported
  double correction_age_s = -1;  // -1 unknown; UBX: upper bound of the age bucket

  // UBX: NED velocity from the receiver. NMEA: horizontal from speed and course, down = 0.
  bool velocity_valid = false;
  std::array<double, 3> vel_ned_mps{};
  bool speed_valid = false;
  double ground_speed_mps = 0;
  double speed_acc_mps = 0;  // 0 when not reported
  bool motion_heading_valid = false;
  double motion_heading_rad = 0;  // course over ground, NED
  double motion_heading_acc_rad = 0;
  bool vehicle_heading_valid = false;
  double vehicle_heading_rad = 0;  // where the vehicle points, NED (headVeh or RELPOSNED)
  double vehicle_heading_acc_rad = 0;
};
static_assert(std::is_trivially_copyable_v<GnssFix>);

// Mapping of the protocol fields to FixStatus: NAV-PVT fixType, flags (gnssFixOK, diffSoln,
// carrSoln) and flags3.invalidLlh (u-blox Interface Description); GGA quality and RMC/VTG posMode
// (NMEA 0183).
FixStatus status_from_nav_pvt(const ubx::NavPvt& m);
FixStatus status_from_gga_quality(int quality);
FixStatus status_from_pos_mode(char mode);  // RMC/VTG posMode

// NAV-PVT -> GnssFix (pure).
GnssFix fix_from_nav_pvt(const ubx::NavPvt& m, MonoTime rx_time);

// Vehicle heading from a moving-base NAV-RELPOSNED: the baseline from the moving base (antenna
// A) to the rover (antenna B), corrected by the antenna-baseline yaw relative to the vehicle's
// forward axis (antennas along the vehicle, base behind rover: 0).
struct RelPosHeadingConfig {
  double baseline_yaw_offset_rad = 0;  // heading(vehicle) = relPosHeading - offset
  bool require_carrier_fixed = true;   // float baselines can be metres off
};

class FixListener {
 public:
  virtual ~FixListener() = default;
  virtual void on_fix(const GnssFix& fix) = 0;
  virtual void on_relposned(const ubx::NavRelPosNed&, MonoTime) {}
  virtual void on_frame_skip(const FrameSkip&) {}
  virtual void on_decode_error(const Frame&, const char* /*what*/) {}
};

struct GnssDecoderConfig {
  // When NAV-PVT frames are present, NMEA sentences are still parsed but produce no fix.
  bool prefer_ubx = true;
  RelPosHeadingConfig relpos{};
  // The latest usable RELPOSNED heading is attached to a NAV-PVT fix when its iTOW is the same
  // or at most relpos_max_age_ms older (the receiver sends both per epoch, in either order).
  // A fix is never held back waiting for it. headVeh from NAV-PVT itself takes precedence.
  bool attach_relpos_heading = true;
  std::uint32_t relpos_max_age_ms = 250;
};

struct DecoderStats {
  std::uint64_t nav_pvt = 0, nav_relposned = 0, gga = 0, rmc = 0, vtg = 0, gst = 0;
  std::uint64_t other_ubx = 0, other_nmea = 0, rtcm = 0;
  std::uint64_t decode_errors = 0;  // right checksum but unusable content (bad length/field)
  std::uint64_t fixes = 0;
};

// Frames -> fixes. UBX: one fix per NAV-PVT. NMEA: one fix per GGA, merged with the RMC of the
// same UTC time and the VTG received since the previous GGA (u-blox sends RMC, VTG, GGA, ...,
// GST per epoch) and the latest GST not older than 1 s; or one per RMC while the stream has
// carried no GGA. A fix is given to the listener at once (no one-epoch delay).
class GnssDecoder final : public FrameListener {
 public:
  explicit GnssDecoder(FixListener& out, GnssDecoderConfig config = {});
  void on_frame(const Frame& f) override;
  void on_skip(const FrameSkip& s) override { out_->on_frame_skip(s); }
  // bytes -> framer -> this decoder
  void feed(std::span<const std::uint8_t> bytes, MonoTime rx_time) {
    framer_.feed(bytes, rx_time, *this);
  }
  void finish() { framer_.finish(*this); }  // end of a recorded stream
  void reset();
  const DecoderStats& stats() const { return stats_; }
  const FramerStats& framer_stats() const { return framer_.stats(); }

 private:
  void on_ubx(const Frame& f);
  void on_nmea(const Frame& f);
  void emit_nmea_fix(MonoTime rx_time);

  FixListener* out_;
  GnssDecoderConfig config_;
  GnssFramer framer_;
  DecoderStats stats_;
  bool ubx_seen_ = false;
  bool gga_seen_ = false;
  // latest NMEA pieces of the epoch
  std::optional<nmea::Rmc> rmc_;
  std::optional<nmea::Vtg> vtg_;
  std::optional<nmea::Gst> gst_;
  std::optional<nmea::Gga> gga_;
  std::optional<ubx::NavRelPosNed> relpos_;  // latest usable one, for heading attachment
};

}  // namespace cahsor::bridge::gps
