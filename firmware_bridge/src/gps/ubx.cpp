#include "cahsor/bridge/gps/ubx.hpp"

#include <cstring>

namespace cahsor::bridge::gps::ubx {

namespace {

// Little-endian readers/writers over a payload.
struct Reader {
  std::span<const std::uint8_t> p;
  std::uint8_t u1(std::size_t o) const { return p[o]; }
  std::int8_t i1(std::size_t o) const { return static_cast<std::int8_t>(p[o]); }
  std::uint16_t u2(std::size_t o) const {
    return static_cast<std::uint16_t>(p[o] | (p[o + 1] << 8));
  }
  std::int16_t i2(std::size_t o) const { return static_cast<std::int16_t>(u2(o)); }
  std::uint32_t u4(std::size_t o) const {
    return static_cast<std::uint32_t>(p[o]) | (static_cast<std::uint32_t>(p[o + 1]) << 8) |
           (static_cast<std::uint32_t>(p[o + 2]) << 16) |
           (static_cast<std::uint32_t>(p[o + 3]) << 24);
  }
  std::int32_t i4(std::size_t o) const { return static_cast<std::int32_t>(u4(o)); }
};

struct Writer {
  std::uint8_t* p;
  void u1(std::size_t o, std::uint8_t v) { p[o] = v; }
  void i1(std::size_t o, std::int8_t v) { p[o] = static_cast<std::uint8_t>(v); }
  void u2(std::size_t o, std::uint16_t v) {
    p[o] = static_cast<std::uint8_t>(v & 0xFF);
    p[o + 1] = static_cast<std::uint8_t>(v >> 8);
  }
  void i2(std::size_t o, std::int16_t v) { u2(o, static_cast<std::uint16_t>(v)); }
  void u4(std::size_t o, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) {
      p[o + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
    }
  }
  void i4(std::size_t o, std::int32_t v) { u4(o, static_cast<std::uint32_t>(v)); }
};

}  // namespace

std::array<std::uint8_t, 2> checksum(std::span<const std::uint8_t> bytes) {
  std::uint8_t a = 0, b = 0;
  for (std::uint8_t x : bytes) {
    a = static_cast<std::uint8_t>(a + x);
    b = static_cast<std::uint8_t>(b + a);
  }
  return {a, b};
}

std::size_t max_payload(std::uint8_t cls, std::uint8_t id) {
  switch (cls) {
    case kClassNav:
      switch (id) {
        case kIdNavPvt:
          return kNavPvtLength;
        case kIdNavRelPosNed:
          return kNavRelPosNedLengthV1;
        case 0x01:  // POSECEF
          return 20;
        case 0x02:  // POSLLH
          return 28;
        case 0x04:  // DOP
          return 18;
        case 0x11:  // VELECEF
          return 20;
        case 0x12:  // VELNED
          return 36;
        case 0x13:  // HPPOSECEF
          return 28;
        case 0x14:  // HPPOSLLH
          return 36;
        case 0x20:  // TIMEGPS
          return 16;
        case 0x21:  // TIMEUTC
          return 20;
        case 0x61:  // EOE
          return 4;
        case 0x35:  // SAT: 8 + 12 * numSvs (u1)
          return 8 + 12 * 255;
        case 0x43:  // SIG: 8 + 16 * numSigs (u1)
          return 8 + 16 * 255;
        default:  // ORB (8 + 6 * numSv) is the largest of the rest
          return 2048;
      }
    case 0x02:  // RXM: RAWX = 16 + 32 * numMeas (u1)
      return 16 + 32 * 255;
    case 0x04:  // INF: text
      return 1024;
    case kClassAck:
      return 2;
    case kClassCfg:
      return 4096;
    case kClassMon:  // MON-VER with many extensions, MON-RF, MON-SPAN
      return 2048;
    case 0x0D:  // TIM
      return 1024;
    case 0x10:  // ESF
      return 1024;
    case 0x13:  // MGA: assistance data
      return 1024;
    case 0x21:  // LOG
      return 1024;
    case 0x27:  // SEC
      return 1024;
    case 0x28:  // HNR
      return 128;
    default:
      return 1024;
  }
}

std::vector<std::uint8_t> encode_frame(std::uint8_t cls, std::uint8_t id,
                                       std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> f;
  f.reserve(payload.size() + kOverhead);
  f.push_back(kSync1);
  f.push_back(kSync2);
  f.push_back(cls);
  f.push_back(id);
  f.push_back(static_cast<std::uint8_t>(payload.size() & 0xFF));
  f.push_back(static_cast<std::uint8_t>((payload.size() >> 8) & 0xFF));
  f.insert(f.end(), payload.begin(), payload.end());
  auto ck = checksum(std::span<const std::uint8_t>(f.data() + 2, f.size() - 2));
  f.push_back(ck[0]);
  f.push_back(ck[1]);
  return f;
}

std::optional<NavPvt> decode_nav_pvt(std::span<const std::uint8_t> payload) {
  if (payload.size() != kNavPvtLength) return std::nullopt;
  Reader r{payload};
  NavPvt m;
  m.itow_ms = r.u4(0);
  m.year = r.u2(4);
  m.month = r.u1(6);
  m.day = r.u1(7);
  m.hour = r.u1(8);
  m.min = r.u1(9);
  m.sec = r.u1(10);
  m.valid = r.u1(11);
  m.t_acc_ns = r.u4(12);
  m.nano_ns = r.i4(16);
  m.fix_type = r.u1(20);
  m.flags = r.u1(21);
  m.flags2 = r.u1(22);
  m.num_sv = r.u1(23);
  m.lon_1e7deg = r.i4(24);
  m.lat_1e7deg = r.i4(28);
  m.height_mm = r.i4(32);
  m.hmsl_mm = r.i4(36);
  m.h_acc_mm = r.u4(40);
  m.v_acc_mm = r.u4(44);
  m.vel_n_mmps = r.i4(48);
  m.vel_e_mmps = r.i4(52);
  m.vel_d_mmps = r.i4(56);
  m.g_speed_mmps = r.i4(60);
  m.head_mot_1e5deg = r.i4(64);
  m.s_acc_mmps = r.u4(68);
  m.head_acc_1e5deg = r.u4(72);
  m.p_dop_0_01 = r.u2(76);
  m.flags3 = r.u1(78);
  for (std::size_t i = 0; i < 5; ++i) {
    m.reserved[i] = r.u1(79 + i);
  }
  m.head_veh_1e5deg = r.i4(84);
  m.mag_dec_1e2deg = r.i2(88);
  m.mag_acc_1e2deg = r.u2(90);
  return m;
}

std::array<std::uint8_t, kNavPvtLength> encode_nav_pvt_payload(const NavPvt& m) {
  std::array<std::uint8_t, kNavPvtLength> p{};
  Writer w{p.data()};
  w.u4(0, m.itow_ms);
  w.u2(4, m.year);
  w.u1(6, m.month);
  w.u1(7, m.day);
  w.u1(8, m.hour);
  w.u1(9, m.min);
  w.u1(10, m.sec);
  w.u1(11, m.valid);
  w.u4(12, m.t_acc_ns);
  w.i4(16, m.nano_ns);
  w.u1(20, m.fix_type);
  w.u1(21, m.flags);
  w.u1(22, m.flags2);
  w.u1(23, m.num_sv);
  w.i4(24, m.lon_1e7deg);
  w.i4(28, m.lat_1e7deg);
  w.i4(32, m.height_mm);
  w.i4(36, m.hmsl_mm);
  w.u4(40, m.h_acc_mm);
  w.u4(44, m.v_acc_mm);
  w.i4(48, m.vel_n_mmps);
  w.i4(52, m.vel_e_mmps);
  w.i4(56, m.vel_d_mmps);
  w.i4(60, m.g_speed_mmps);
  w.i4(64, m.head_mot_1e5deg);
  w.u4(68, m.s_acc_mmps);
  w.u4(72, m.head_acc_1e5deg);
  w.u2(76, m.p_dop_0_01);
  w.u1(78, m.flags3);
  for (std::size_t i = 0; i < 5; ++i) {
    w.u1(79 + i, m.reserved[i]);
  }
  w.i4(84, m.head_veh_1e5deg);
  w.i2(88, m.mag_dec_1e2deg);
  w.u2(90, m.mag_acc_1e2deg);
  return p;
}

std::vector<std::uint8_t> encode_nav_pvt(const NavPvt& m) {
  auto p = encode_nav_pvt_payload(m);
  return encode_frame(kClassNav, kIdNavPvt, p);
}

std::optional<NavRelPosNed> decode_nav_relposned(std::span<const std::uint8_t> payload) {
  Reader r{payload};
  NavRelPosNed m;
  if (payload.size() == kNavRelPosNedLengthV1 && payload[0] == 0x01) {
    m.version = 1;
    m.ref_station_id = r.u2(2);
    m.itow_ms = r.u4(4);
    m.rel_pos_n_cm = r.i4(8);
    m.rel_pos_e_cm = r.i4(12);
    m.rel_pos_d_cm = r.i4(16);
    m.rel_pos_length_cm = r.i4(20);
    m.rel_pos_heading_1e5deg = r.i4(24);
    m.rel_pos_hp_n_0_1mm = r.i1(32);
    m.rel_pos_hp_e_0_1mm = r.i1(33);
    m.rel_pos_hp_d_0_1mm = r.i1(34);
    m.rel_pos_hp_length_0_1mm = r.i1(35);
    m.acc_n_0_1mm = r.u4(36);
    m.acc_e_0_1mm = r.u4(40);
    m.acc_d_0_1mm = r.u4(44);
    m.acc_length_0_1mm = r.u4(48);
    m.acc_heading_1e5deg = r.u4(52);
    m.flags = r.u4(60);
    return m;
  }
  if (payload.size() == kNavRelPosNedLengthV0 && payload[0] == 0x00) {
    // M8P layout: 0 version, 2 refStationId, 4 iTOW, 8/12/16 relPosN/E/D cm,
    // 20/21/22 relPosHPN/E/D, 23 reserved, 24/28/32 accN/E/D, 36 flags.
    m.version = 0;
    m.ref_station_id = r.u2(2);
    m.itow_ms = r.u4(4);
    m.rel_pos_n_cm = r.i4(8);
    m.rel_pos_e_cm = r.i4(12);
    m.rel_pos_d_cm = r.i4(16);
    m.rel_pos_hp_n_0_1mm = r.i1(20);
    m.rel_pos_hp_e_0_1mm = r.i1(21);
    m.rel_pos_hp_d_0_1mm = r.i1(22);
    m.acc_n_0_1mm = r.u4(24);
    m.acc_e_0_1mm = r.u4(28);
    m.acc_d_0_1mm = r.u4(32);
    // v0 flags: bit0 gnssFixOK, bit1 diffSoln, bit2 relPosValid, bits3-4 carrSoln, bit5
    // isMoving, bit6 refPosMiss, bit7 refObsMiss: the same bits as v1 (no heading bits).
    m.flags = r.u4(36) & 0xFF;
    return m;
  }
  return std::nullopt;
}

std::vector<std::uint8_t> encode_nav_relposned_payload(const NavRelPosNed& m) {
  if (m.version == 0) {
    std::vector<std::uint8_t> p(kNavRelPosNedLengthV0, 0);
    Writer w{p.data()};
    w.u1(0, 0);
    w.u2(2, m.ref_station_id);
    w.u4(4, m.itow_ms);
    w.i4(8, m.rel_pos_n_cm);
    w.i4(12, m.rel_pos_e_cm);
    w.i4(16, m.rel_pos_d_cm);
    w.i1(20, m.rel_pos_hp_n_0_1mm);
    w.i1(21, m.rel_pos_hp_e_0_1mm);
    w.i1(22, m.rel_pos_hp_d_0_1mm);
    w.u4(24, m.acc_n_0_1mm);
    w.u4(28, m.acc_e_0_1mm);
    w.u4(32, m.acc_d_0_1mm);
    w.u4(36, m.flags & 0xFF);
    return p;
  }
  std::vector<std::uint8_t> p(kNavRelPosNedLengthV1, 0);
  Writer w{p.data()};
  w.u1(0, 1);
  w.u2(2, m.ref_station_id);
  w.u4(4, m.itow_ms);
  w.i4(8, m.rel_pos_n_cm);
  w.i4(12, m.rel_pos_e_cm);
  w.i4(16, m.rel_pos_d_cm);
  w.i4(20, m.rel_pos_length_cm);
  w.i4(24, m.rel_pos_heading_1e5deg);
  w.i1(32, m.rel_pos_hp_n_0_1mm);
  w.i1(33, m.rel_pos_hp_e_0_1mm);
  w.i1(34, m.rel_pos_hp_d_0_1mm);
  w.i1(35, m.rel_pos_hp_length_0_1mm);
  w.u4(36, m.acc_n_0_1mm);
  w.u4(40, m.acc_e_0_1mm);
  w.u4(44, m.acc_d_0_1mm);
  w.u4(48, m.acc_length_0_1mm);
  w.u4(52, m.acc_heading_1e5deg);
  w.u4(60, m.flags);
  return p;
}

std::vector<std::uint8_t> encode_nav_relposned(const NavRelPosNed& m) {
  auto p = encode_nav_relposned_payload(m);
  return encode_frame(kClassNav, kIdNavRelPosNed, p);
}

}  // namespace cahsor::bridge::gps::ubx
