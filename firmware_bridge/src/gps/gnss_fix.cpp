#include "cahsor/bridge/gps/gnss_fix.hpp"

#include <cmath>
#include <numbers>
#include <string_view>

namespace cahsor::bridge::gps {

namespace {

constexpr double kKnotsToMps = 1852.0 / 3600.0;

double correction_age_bucket_s(std::uint8_t code) {
  // NAV-PVT flags3 lastCorrectionAge: upper bound of each bucket (12: >= 120 s).
  static constexpr double kUpper[] = {-1, 1, 2, 5, 10, 15, 20, 30, 45, 60, 90, 120, 120};
  return code < std::size(kUpper) ? kUpper[code] : 120.0;
}

bool usable_relpos_heading(const ubx::NavRelPosNed& r, const RelPosHeadingConfig& c) {
  if (r.version < 1) return false;  // v0 has no heading
  if (!r.gnss_fix_ok() || !r.rel_pos_valid() || !r.rel_pos_heading_valid()) return false;
  if (c.require_carrier_fixed && r.carr_soln() != 2) return false;
  return true;
}

double wrap_2pi(double a) {
  a = std::fmod(a, 2 * std::numbers::pi);
  return a < 0 ? a + 2 * std::numbers::pi : a;
}

}  // namespace

const char* to_string(FixType t) {
  switch (t) {
    case FixType::kNone:
      return "none";
    case FixType::kDeadReckoning:
      return "dead_reckoning";
    case FixType::k2D:
      return "2d";
    case FixType::k3D:
      return "3d";
    case FixType::kGnssDeadReckoning:
      return "gnss_dead_reckoning";
    case FixType::kTimeOnly:
      return "time_only";
  }
  return "?";
}

const char* to_string(FixStatus s) {
  switch (s) {
    case FixStatus::kInvalid:
      return "invalid";
    case FixStatus::kAutonomous:
      return "autonomous";
    case FixStatus::kDgnss:
      return "dgnss";
    case FixStatus::kRtkFloat:
      return "rtk_float";
    case FixStatus::kRtkFixed:
      return "rtk_fixed";
    case FixStatus::kDeadReckoning:
      return "dead_reckoning";
    case FixStatus::kTimeOnly:
      return "time_only";
  }
  return "?";
}

FixStatus status_from_nav_pvt(const ubx::NavPvt& m) {
  if (m.fix_type == 5) return FixStatus::kTimeOnly;
  if (m.fix_type == 0 || m.fix_type > 5) return FixStatus::kInvalid;
  if (!m.gnss_fix_ok()) return FixStatus::kInvalid;
  if (m.fix_type == 1) return FixStatus::kDeadReckoning;
  if (m.invalid_llh()) return FixStatus::kInvalid;
  if (m.carr_soln() == 2) return FixStatus::kRtkFixed;
  if (m.carr_soln() == 1) return FixStatus::kRtkFloat;
  if (m.diff_soln()) return FixStatus::kDgnss;
  return FixStatus::kAutonomous;
}

FixStatus status_from_gga_quality(int q) {
  switch (q) {
    case 1:
      return FixStatus::kAutonomous;
    case 2:
      return FixStatus::kDgnss;
    case 3:
      return FixStatus::kAutonomous;  // PPS: a precise standalone fix
    case 4:
      return FixStatus::kRtkFixed;
    case 5:
      return FixStatus::kRtkFloat;
    case 6:
      return FixStatus::kDeadReckoning;
    default:
      return FixStatus::kInvalid;  // 0 none, 7 manual, 8 simulator: not a live fix
  }
}

FixStatus status_from_pos_mode(char mode) {
  switch (mode) {
    case 'A':
      return FixStatus::kAutonomous;
    case 'P':
      return FixStatus::kAutonomous;
    case 'D':
      return FixStatus::kDgnss;
    case 'F':
      return FixStatus::kRtkFloat;
    case 'R':
      return FixStatus::kRtkFixed;
    case 'E':
      return FixStatus::kDeadReckoning;
    default:
      return FixStatus::kInvalid;  // N, M, S, absent
  }
}

GnssFix fix_from_nav_pvt(const ubx::NavPvt& m, MonoTime rx_time) {
  GnssFix f;
  f.rx_time = rx_time;
  f.source = FixSource::kUbxNavPvt;
  f.fix_type = m.fix_type <= 5 ? static_cast<FixType>(m.fix_type) : FixType::kNone;
  f.status = status_from_nav_pvt(m);
  // Out-of-range coordinates can only come from a corrupted (yet checksummed) frame.
  const bool in_range = std::abs(m.lat_1e7deg) <= 900000000 && std::abs(m.lon_1e7deg) <= 1800000000;
  f.position_valid =
      m.gnss_fix_ok() && m.fix_type >= 2 && m.fix_type <= 4 && !m.invalid_llh() && in_range;
  f.itow_valid = true;
  f.itow_ms = m.itow_ms;
  f.date_valid = m.valid & 0x01;
  f.time_valid = m.valid & 0x02;
  f.year = m.year;
  f.month = m.month;
  f.day = m.day;
  f.hour = m.hour;
  f.minute = m.min;
  f.second = m.sec + m.nano_ns * 1e-9;
  f.lat_deg = m.lat_1e7deg * 1e-7;
  f.lon_deg = m.lon_1e7deg * 1e-7;
  f.height_valid = f.position_valid && m.fix_type != 2;
  f.height_ellipsoid_m = m.height_mm * 1e-3;
  f.height_msl_m = m.hmsl_mm * 1e-3;
  f.h_acc_valid = true;
  f.v_acc_valid = true;
  f.h_acc_m = m.h_acc_mm * 1e-3;
  f.v_acc_m = m.v_acc_mm * 1e-3;
  f.num_sv = m.num_sv;
  f.pdop = m.p_dop_0_01 * 0.01;
  f.correction_age_s = correction_age_bucket_s(m.last_correction_age());
  const bool vel_ok = m.gnss_fix_ok() && m.fix_type >= 1 && m.fix_type <= 4;
  f.velocity_valid = vel_ok;
  f.vel_ned_mps = {m.vel_n_mmps * 1e-3, m.vel_e_mmps * 1e-3, m.vel_d_mmps * 1e-3};
  f.speed_valid = vel_ok;
  f.ground_speed_mps = m.g_speed_mmps * 1e-3;
  f.speed_acc_mps = m.s_acc_mmps * 1e-3;
  f.motion_heading_valid = vel_ok;
  f.motion_heading_rad = wrap_2pi(m.head_mot_1e5deg * 1e-5 * kDegToRad);
  f.motion_heading_acc_rad = m.head_acc_1e5deg * 1e-5 * kDegToRad;
  if (m.head_veh_valid()) {
    // headVeh shares headAcc with headMot (there is no separate accuracy field).
    f.vehicle_heading_valid = true;
    f.vehicle_heading_rad = wrap_2pi(m.head_veh_1e5deg * 1e-5 * kDegToRad);
    f.vehicle_heading_acc_rad = f.motion_heading_acc_rad;
  }
  return f;
}

GnssDecoder::GnssDecoder(FixListener& out, GnssDecoderConfig config)
    : out_(&out), config_(config) {}

void GnssDecoder::reset() {
  framer_.reset();
  rmc_.reset();
  vtg_.reset();
  gst_.reset();
  gga_.reset();
  relpos_.reset();
}

void GnssDecoder::on_frame(const Frame& f) {
  switch (f.kind) {
    case FrameKind::kUbx:
      on_ubx(f);
      break;
    case FrameKind::kNmea:
      on_nmea(f);
      break;
    case FrameKind::kRtcm3:
      ++stats_.rtcm;
      break;
  }
}

void GnssDecoder::on_ubx(const Frame& f) {
  if (f.ubx_class == ubx::kClassNav && f.ubx_id == ubx::kIdNavPvt) {
    auto m = ubx::decode_nav_pvt(f.ubx_payload);
    if (!m) {
      ++stats_.decode_errors;
      out_->on_decode_error(f, "NAV-PVT payload length is not 92");
      return;
    }
    ++stats_.nav_pvt;
    ubx_seen_ = true;
    GnssFix fix = fix_from_nav_pvt(*m, f.rx_time);
    if (!fix.vehicle_heading_valid && config_.attach_relpos_heading && relpos_) {
      const std::uint32_t age = m->itow_ms - relpos_->itow_ms;  // wraps like iTOW (unsigned)
      if (age <= config_.relpos_max_age_ms) {
        fix.vehicle_heading_valid = true;
        fix.vehicle_heading_rad = wrap_2pi(relpos_->rel_pos_heading_1e5deg * 1e-5 * kDegToRad -
                                           config_.relpos.baseline_yaw_offset_rad);
        fix.vehicle_heading_acc_rad = relpos_->acc_heading_1e5deg * 1e-5 * kDegToRad;
      }
    }
    ++stats_.fixes;
    out_->on_fix(fix);
    return;
  }
  if (f.ubx_class == ubx::kClassNav && f.ubx_id == ubx::kIdNavRelPosNed) {
    auto r = ubx::decode_nav_relposned(f.ubx_payload);
    if (!r) {
      ++stats_.decode_errors;
      out_->on_decode_error(f, "NAV-RELPOSNED payload is neither v0 (40 bytes) nor v1 (64)");
      return;
    }
    ++stats_.nav_relposned;
    if (usable_relpos_heading(*r, config_.relpos)) relpos_ = *r;
    out_->on_relposned(*r, f.rx_time);
    return;
  }
  ++stats_.other_ubx;
}

void GnssDecoder::on_nmea(const Frame& f) {
  std::string_view line(reinterpret_cast<const char*>(f.bytes.data()), f.bytes.size());
  auto body = nmea::verify(line);
  if (!body) {  // the framer checked it already; kept for frames built by hand
    ++stats_.decode_errors;
    out_->on_decode_error(f, "NMEA checksum");
    return;
  }
  std::string_view type = nmea::sentence_type(*body);
  auto bad = [&](const char* what) {
    ++stats_.decode_errors;
    out_->on_decode_error(f, what);
  };
  if (type == "GGA") {
    auto m = nmea::parse_gga(*body);
    if (!m) return bad("malformed GGA field");
    ++stats_.gga;
    gga_seen_ = true;
    gga_ = std::move(m);
    emit_nmea_fix(f.rx_time);
    vtg_.reset();  // a VTG belongs to the epoch before the next GGA
  } else if (type == "RMC") {
    auto m = nmea::parse_rmc(*body);
    if (!m) return bad("malformed RMC field");
    ++stats_.rmc;
    rmc_ = std::move(m);
    if (!gga_seen_) emit_nmea_fix(f.rx_time);
  } else if (type == "VTG") {
    auto m = nmea::parse_vtg(*body);
    if (!m) return bad("malformed VTG field");
    ++stats_.vtg;
    vtg_ = std::move(m);
  } else if (type == "GST") {
    auto m = nmea::parse_gst(*body);
    if (!m) return bad("malformed GST field");
    ++stats_.gst;
    gst_ = std::move(m);
  } else {
    ++stats_.other_nmea;
  }
}

void GnssDecoder::emit_nmea_fix(MonoTime rx_time) {
  if (config_.prefer_ubx && ubx_seen_) return;
  GnssFix fix;
  fix.rx_time = rx_time;
  fix.source = FixSource::kNmea;
  std::optional<nmea::UtcTime> t;
  bool have_pos = false;
  if (gga_) {
    const auto& g = *gga_;
    t = g.time;
    fix.status = status_from_gga_quality(g.quality);
    fix.fix_type = g.quality == 0   ? FixType::kNone
                   : g.quality == 6 ? FixType::kDeadReckoning
                   : g.alt_msl_m    ? FixType::k3D
                                    : FixType::k2D;
    if (g.lat_deg && g.lon_deg) {
      have_pos = true;
      fix.lat_deg = *g.lat_deg;
      fix.lon_deg = *g.lon_deg;
    }
    if (g.alt_msl_m) {
      fix.height_valid = true;
      fix.height_msl_m = *g.alt_msl_m;
      fix.height_ellipsoid_m = *g.alt_msl_m + g.geoid_sep_m.value_or(0.0);
    }
    fix.num_sv = g.num_sv.value_or(0);
    fix.hdop = g.hdop.value_or(0.0);
    if (g.diff_age_s) fix.correction_age_s = *g.diff_age_s;
  }
  // RMC of the same epoch (or the only source when the stream has no GGA).
  const nmea::Rmc* rmc = nullptr;
  if (rmc_) {
    if (!gga_) {
      rmc = &*rmc_;
    } else if (t && rmc_->time &&
               std::abs(rmc_->time->seconds_of_day() - t->seconds_of_day()) < 1e-3) {
      rmc = &*rmc_;
    }
  }
  if (!gga_ && rmc) {
    t = rmc->time;
    fix.status =
        rmc->valid ? (rmc->pos_mode ? status_from_pos_mode(rmc->pos_mode) : FixStatus::kAutonomous)
                   : FixStatus::kInvalid;
    fix.fix_type = fix.status == FixStatus::kInvalid ? FixType::kNone : FixType::k2D;
    if (rmc->lat_deg && rmc->lon_deg) {
      have_pos = true;
      fix.lat_deg = *rmc->lat_deg;
      fix.lon_deg = *rmc->lon_deg;
    }
  }
  if (t) {
    fix.time_valid = true;
    fix.hour = t->hour;
    fix.minute = t->minute;
    fix.second = t->second;
  }
  if (rmc_ && rmc_->date) {  // the date of the latest RMC (the only sentence with one)
    fix.date_valid = true;
    fix.year = rmc_->date->year;
    fix.month = rmc_->date->month;
    fix.day = rmc_->date->day;
  }
  std::optional<double> speed, course;
  if (rmc && rmc->valid) {
    if (rmc->speed_knots) speed = *rmc->speed_knots * kKnotsToMps;
    course = rmc->course_deg;
  }
  if (vtg_ &&
      (vtg_->pos_mode == 0 || status_from_pos_mode(vtg_->pos_mode) != FixStatus::kInvalid)) {
    if (!speed) {
      if (vtg_->speed_kmh) {
        speed = *vtg_->speed_kmh / 3.6;
      } else if (vtg_->speed_knots) {
        speed = *vtg_->speed_knots * kKnotsToMps;
      }
    }
    if (!course) course = vtg_->course_true_deg;
  }
  const bool live = fix.status != FixStatus::kInvalid && fix.status != FixStatus::kTimeOnly;
  // Dead reckoning (GGA quality 6, mode E) is an estimate, not a GNSS fix: like UBX fixType 1 it
  // is not a valid position (the speed from it is still reported).
  fix.position_valid = live && have_pos && fix.status != FixStatus::kDeadReckoning;
  if (speed && live) {
    fix.speed_valid = true;
    fix.ground_speed_mps = *speed;
    if (course) {
      fix.motion_heading_valid = true;
      fix.motion_heading_rad = wrap_2pi(*course * kDegToRad);
      fix.velocity_valid = true;
      fix.vel_ned_mps = {*speed * std::cos(fix.motion_heading_rad),
                         *speed * std::sin(fix.motion_heading_rad), 0.0};
    }
  }
  if (gst_ && t && gst_->time) {
    double dt = t->seconds_of_day() - gst_->time->seconds_of_day();
    if (dt < 0) dt += 86400.0;  // across midnight
    if (dt <= 1.0 + 1e-6) {
      if (gst_->std_lat_m && gst_->std_lon_m) {
        fix.h_acc_valid = true;
        fix.h_acc_m = std::hypot(*gst_->std_lat_m, *gst_->std_lon_m);
      }
      if (gst_->std_alt_m) {
        fix.v_acc_valid = true;
        fix.v_acc_m = *gst_->std_alt_m;
      }
    }
  }
  ++stats_.fixes;
  out_->on_fix(fix);
}

}  // namespace cahsor::bridge::gps
