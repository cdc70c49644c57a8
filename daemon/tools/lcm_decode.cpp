// cahsor-lcm-decode: reads an LCM event log (lcm-logger output) and prints every event of the
// cahsord channels decoded, one line each, or a per-channel summary. There is no python3-lcm on
// Debian; this is how tests and people read recordings without lcm-spy.
//   cahsor-lcm-decode LOG [--summary] [--channel NAME]
// Exit status 1 when the log cannot be read or an event on a known channel does not decode.

#include <lcm/lcm-cpp.hpp>

#include <cahsor/can_frame_batch_t.hpp>
#include <cahsor/filter_decision_t.hpp>
#include <cahsor/filtered_command_t.hpp>
#include <cahsor/gps_fix_t.hpp>
#include <cahsor/human_command_t.hpp>
#include <cahsor/image_t.hpp>
#include <cahsor/imu_sample_t.hpp>
#include <cahsor/perception_t.hpp>
#include <cahsor/plan_t.hpp>
#include <cahsor/pose_t.hpp>
#include <cahsor/representation_t.hpp>
#include <cahsor/serial_chunk_t.hpp>
#include <cahsor/supervisor_state_t.hpp>
#include <cahsor/teleop_cmd_t.hpp>
#include <cahsor/thread_health_t.hpp>
#include <cahsor/vehicle_state_t.hpp>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <string>

namespace {

using Printer = std::function<bool(const void*, int, std::string&)>;

template <typename T>
bool decode(const void* d, int n, T& m) {
  return m.decode(d, 0, n) == n;
}

std::string reasons(const std::vector<cahsor::reason_t>& rs) {
  std::string s;
  for (const auto& r : rs)
    s += (s.empty() ? "" : "; ") + std::to_string(r.code) + " " + r.text;
  return "[" + s + "]";
}

std::map<std::string, std::pair<const char*, Printer>> printers() {
  std::map<std::string, std::pair<const char*, Printer>> p;
  p["CAHSOR_CMD"] = {
      "filtered_command_t", [](const void* d, int n, std::string& o) {
        char b[512];
        cahsor::filtered_command_t m{};
        if (!decode(d, n, m)) return false;
        std::snprintf(
            b, sizeof b, "tick=%lld state=%d human=%.3f/%.3f out=%.3f/%.3f sent=%d cap=%.2f",
            static_cast<long long>(m.tick), m.state, m.human_speed_mps, m.human_steering_rad,
            m.out_speed_mps, m.out_steering_rad, m.frame_sent, m.speed_cap_mps);
        o = b + (" clamps=" + reasons(m.reasons)) + " src=" + std::to_string(m.command_source);
        return true;
      }};
  p["CAHSOR_SUPERVISOR"] = {
      "supervisor_state_t", [](const void* d, int n, std::string& o) {
        char b[512];
        cahsor::supervisor_state_t m{};
        if (!decode(d, n, m)) return false;
        std::snprintf(b, sizeof b,
                      "state=%d prev=%d transitions=%lld flags=0x%llx action=%d repr=%d cap=%.2f "
                      "can=%d engaged=%d",
                      m.state, m.previous_state, static_cast<long long>(m.transitions),
                      static_cast<unsigned long long>(m.flags), m.action, m.representation,
                      m.speed_cap_mps, m.can_enabled, m.engaged);
        o = b + (" reason=" + reasons({m.reason}) + " active=" + reasons(m.active)) +
            " src=" + std::to_string(m.command_source) +
            " autonomous=" + std::to_string(int{m.autonomous});
        return true;
      }};
  p["CAHSOR_VEHICLE_STATE"] = {
      "vehicle_state_t", [](const void* d, int n, std::string& o) {
        char b[512];
        cahsor::vehicle_state_t m{};
        if (!decode(d, n, m)) return false;
        std::snprintf(b, sizeof b,
                      "v=%.3f steer=%.3f state=%d mode=%d error=0x%04x bus=%d rx=%lld tx=%lld "
                      "tx_failed=%lld dropped=%lld malformed=%lld lost=%lld",
                      m.linear_velocity_mps, m.steering_angle_rad, m.vehicle_state, m.control_mode,
                      static_cast<unsigned>(m.error_code), m.bus_state,
                      static_cast<long long>(m.rx_frames), static_cast<long long>(m.tx_frames),
                      static_cast<long long>(m.tx_failed), static_cast<long long>(m.rx_dropped),
                      static_cast<long long>(m.rx_malformed),
                      static_cast<long long>(m.transport_lost));
        o = b;
        return true;
      }};
  p["CAHSOR_HUMAN_CMD"] = {"human_command_t", [](const void* d, int n, std::string& o) {
                             char b[512];
                             cahsor::human_command_t m{};
                             if (!decode(d, n, m)) return false;
                             std::snprintf(b, sizeof b,
                                           "seq=%lld source=%d speed=%.3f steer=%.3f engage=%d "
                                           "autonomy=%d",
                                           static_cast<long long>(m.seq), m.source, m.speed_mps,
                                           m.steering_rad, m.engage, m.autonomy);
                             o = b;
                             return true;
                           }};
  p["CAHSOR_IMU"] = {"imu_sample_t", [](const void* d, int n, std::string& o) {
                       char b[512];
                       cahsor::imu_sample_t m{};
                       if (!decode(d, n, m)) return false;
                       std::snprintf(b, sizeof b, "seq=%lld acc=%.3f,%.3f,%.3f gyro=%.4f,%.4f,%.4f",
                                     static_cast<long long>(m.seq), m.accel_mps2[0],
                                     m.accel_mps2[1], m.accel_mps2[2], m.gyro_radps[0],
                                     m.gyro_radps[1], m.gyro_radps[2]);
                       o = b;
                       return true;
                     }};
  p["CAHSOR_GPS"] = {"gps_fix_t", [](const void* d, int n, std::string& o) {
                       char b[512];
                       cahsor::gps_fix_t m{};
                       if (!decode(d, n, m)) return false;
                       std::snprintf(b, sizeof b,
                                     "fix=%d sv=%d lat=%.7f lon=%.7f enu=%.3f,%.3f,%.3f",
                                     m.fix_type, m.num_sv, m.latitude_deg, m.longitude_deg,
                                     m.enu_m[0], m.enu_m[1], m.enu_m[2]);
                       o = b;
                       return true;
                     }};
  p["CAHSOR_HEALTH"] = {
      "thread_health_t", [](const void* d, int n, std::string& o) {
        cahsor::thread_health_t m{};
        if (!decode(d, n, m)) return false;
        o = "watchdog_ok=" + std::to_string(m.watchdog_ok) +
            " pings=" + std::to_string(m.watchdog_pings);
        for (const auto& t : m.threads) {
          char b[200];
          std::snprintf(
              b, sizeof b,
              " | %s%s rate=%.1f loops=%lld overruns=%lld late_max=%lldus allocs=%lld started=%d",
              t.name.c_str(), t.critical ? "*" : "", t.rate_hz, static_cast<long long>(t.loops),
              static_cast<long long>(t.overruns), static_cast<long long>(t.max_late_ns / 1000),
              static_cast<long long>(t.allocations), t.started ? 1 : 0);
          o += b;
        }
        for (const auto& q : m.queues) {
          o += " | q:" + q.name + " hw=" + std::to_string(q.high_water) + "/" +
               std::to_string(q.capacity) + " drop=" + std::to_string(q.dropped);
        }
        return true;
      }};
  p["CAHSOR_PERCEPTION"] = {
      "perception_t", [](const void* d, int n, std::string& o) {
        char b[320];
        cahsor::perception_t m{};
        if (!decode(d, n, m)) return false;
        std::snprintf(
            b, sizeof b,
            "seq=%lld frame_seq=%lld frame_t_ns=%lld skipped=%lld extract_us=%d "
            "grid=%dx%d visible=%.2f vehicle_visible=%.2f vehicle_rgb=%.3f,%.3f,%.3f",
            static_cast<long long>(m.seq), static_cast<long long>(m.frame_seq),
            static_cast<long long>(m.frame_t_ns), static_cast<long long>(m.frames_skipped),
            m.extract_us, m.rows, m.cols, static_cast<double>(m.grid_visible_mean),
            static_cast<double>(m.vehicle_visible), static_cast<double>(m.vehicle_mean_rgb[0]),
            static_cast<double>(m.vehicle_mean_rgb[1]), static_cast<double>(m.vehicle_mean_rgb[2]));
        o = b;
        return true;
      }};
  p["CAHSOR_REPRESENTATION"] = {
      "representation_t", [](const void* d, int n, std::string& o) {
        char b[400];
        cahsor::representation_t m{};
        if (!decode(d, n, m)) return false;
        std::snprintf(b, sizeof b,
                      "seq=%lld vs_t_ns=%lld vs_frame_t_ns=%lld vs_frame_seq=%lld i_t_ns=%lld "
                      "ahead_s=%.2f visible=%.2f speed=%.2f,%.2f novelty vs=%.2f i=%.2f vsi=%.2f "
                      "vs_status=%d renewed vs=%d i=%d tried=%d maps=%d us patch=%d vs=%d i=%d "
                      "novelty=%d step=%d",
                      static_cast<long long>(m.seq), static_cast<long long>(m.vs_t_ns),
                      static_cast<long long>(m.vs_frame_t_ns),
                      static_cast<long long>(m.vs_frame_seq), static_cast<long long>(m.i_t_ns),
                      static_cast<double>(m.predict_ahead_s), static_cast<double>(m.patch_visible),
                      static_cast<double>(m.speed_vx), static_cast<double>(m.speed_vy),
                      static_cast<double>(m.novelty_vs), static_cast<double>(m.novelty_i),
                      static_cast<double>(m.novelty_vsi), m.vs_status, m.vs_renewed ? 1 : 0,
                      m.i_renewed ? 1 : 0, m.frames_tried, m.maps_built, m.patch_us, m.vs_us,
                      m.i_us, m.novelty_us, m.compute_us);
        o = b;
        return true;
      }};
  p["CAHSOR_PLAN"] = {
      "plan_t", [](const void* d, int n, std::string& o) {
        char b[400];
        cahsor::plan_t m{};
        if (!decode(d, n, m)) return false;
        std::snprintf(b, sizeof b,
                      "seq=%lld pose_t_ns=%lld speed=%.3f steer=%.4f waypoint=%d done=%d cost=%.3f "
                      "feasible=%d/%d creep=%d queries=%d unknown=%d novel=%d "
                      "over(sliding,roll,bump)=%d,%d,%d "
                      "new_cells=%d cycle_us=%d",
                      static_cast<long long>(m.seq), static_cast<long long>(m.pose_t_ns),
                      m.speed_mps, m.steer_rad, m.waypoint, m.course_done ? 1 : 0,
                      static_cast<double>(m.cost), m.feasible_samples, m.samples, m.creep ? 1 : 0,
                      m.queries, m.unknown_steps, m.novel_steps, m.infeasible_sliding,
                      m.infeasible_roll, m.infeasible_bumpiness, m.new_cells, m.cycle_us);
        o = b;
        return true;
      }};
  p["CAHSOR_POSE"] = {"pose_t", [](const void* d, int n, std::string& o) {
                        char b[320];
                        cahsor::pose_t m{};
                        if (!decode(d, n, m)) return false;
                        std::snprintf(
                            b, sizeof b,
                            "seq=%lld valid=%d gnss=%d x=%.3f y=%.3f yaw=%.4f course=%.4f "
                            "vx=%.3f vy=%.3f yaw_rate=%.4f roll=%.4f pitch=%.4f",
                            static_cast<long long>(m.seq), m.valid ? 1 : 0, m.gnss ? 1 : 0, m.x_m,
                            m.y_m, m.yaw_rad, m.course_rad, m.vx_mps, m.vy_mps, m.yaw_rate_rads,
                            m.roll_rad, m.pitch_rad);
                        o = b;
                        return true;
                      }};
  auto frames = [](const void* d, int n, std::string& o) {
    cahsor::can_frame_batch_t m{};
    if (!decode(d, n, m)) return false;
    o = "dir=" + std::to_string(m.direction) + " n=" + std::to_string(m.num_frames);
    for (const auto& f : m.frames) {
      char b[64];
      std::snprintf(b, sizeof b, " %03x#", static_cast<unsigned>(f.id) & 0x1FFFFFFFU);
      o += b;
      for (int i = 0; i < f.dlc && i < 8; ++i) {
        std::snprintf(b, sizeof b, "%02x",
                      static_cast<unsigned>(static_cast<std::uint8_t>(f.data[i])));
        o += b;
      }
    }
    return true;
  };
  p["CAHSOR_CAN_RX"] = {"can_frame_batch_t", frames};
  p["CAHSOR_CAN_TX"] = {"can_frame_batch_t", frames};
  auto raw = [](const void* d, int n, std::string& o) {
    cahsor::serial_chunk_t m{};
    if (!decode(d, n, m)) return false;
    o = m.device + " offset=" + std::to_string(m.offset) + " bytes=" + std::to_string(m.num_bytes);
    return true;
  };
  p["CAHSOR_IMU_RAW"] = {"serial_chunk_t", raw};
  p["CAHSOR_GPS_RAW"] = {"serial_chunk_t", raw};
  p["CAHSOR_CAMERA"] = {"image_t", [](const void* d, int n, std::string& o) {
                          cahsor::image_t m{};
                          if (!decode(d, n, m)) return false;
                          o = std::to_string(m.width) + "x" + std::to_string(m.height);
                          return true;
                        }};
  p["CAHSOR_TELEOP"] = {"teleop_cmd_t", [](const void* d, int n, std::string& o) {
                          cahsor::teleop_cmd_t m{};
                          if (!decode(d, n, m)) return false;
                          o = m.sender + " speed=" + std::to_string(m.speed_mps) +
                              " steer=" + std::to_string(m.steering_rad) +
                              " enabled=" + std::to_string(m.enabled);
                          return true;
                        }};
  p["CAHSOR_FILTER"] = {
      "filter_decision_t", [](const void* d, int n, std::string& o) {
        char b[512];
        cahsor::filter_decision_t m{};
        if (!decode(d, n, m)) return false;
        auto f = [](float x) { return static_cast<double>(x); };
        std::snprintf(b, sizeof b,
                      "tick=%lld outcome=%d repr=%d binding=%d human=%.3f/%.3f chosen=%.3f/%.3f "
                      "pred_human=%.3g,%.3g,%.3g pred_chosen=%.3g,%.3g,%.3g novelty=%.3g/%.3g "
                      "high=%d cand=%d feasible=%d us=%.0f",
                      static_cast<long long>(m.tick), m.outcome, m.representation, m.binding,
                      m.human_speed_mps, m.human_steering_rad, m.chosen_speed_mps,
                      m.chosen_steering_rad, f(m.pred_human[0]), f(m.pred_human[1]),
                      f(m.pred_human[2]), f(m.pred_chosen[0]), f(m.pred_chosen[1]),
                      f(m.pred_chosen[2]), f(m.novelty), f(m.novelty_threshold), m.novelty_high,
                      m.num_candidates, m.num_feasible, static_cast<double>(m.compute_ns) * 1e-3);
        o = b + (" model=" + m.model_id + " reason=" + reasons({m.reason}));
        return true;
      }};
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path, only;
  bool summary = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--summary")
      summary = true;
    else if (a == "--channel" && i + 1 < argc)
      only = argv[++i];
    else if (path.empty() && a[0] != '-')
      path = a;
    else {
      std::fprintf(stderr, "usage: cahsor-lcm-decode LOG [--summary] [--channel NAME]\n");
      return 2;
    }
  }
  if (path.empty()) {
    std::fprintf(stderr, "usage: cahsor-lcm-decode LOG [--summary] [--channel NAME]\n");
    return 2;
  }
  lcm::LogFile log(path, "r");
  if (!log.good()) {
    std::fprintf(stderr, "cahsor-lcm-decode: cannot read %s\n", path.c_str());
    return 1;
  }
  const auto table = printers();
  std::map<std::string, std::pair<long, long>> counts;  // channel -> (events, undecodable)
  int status = 0;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    if (!only.empty() && e->channel != only) continue;
    auto& c = counts[e->channel];
    ++c.first;
    const auto it = table.find(e->channel);
    if (it == table.end()) continue;
    std::string line;
    if (!it->second.second(e->data, e->datalen, line)) {
      ++c.second;
      status = 1;
      std::fprintf(stderr, "cahsor-lcm-decode: event %lld on %s does not decode as %s\n",
                   static_cast<long long>(e->eventnum), e->channel.c_str(), it->second.first);
      continue;
    }
    if (!summary) {
      std::printf("%lld %s %s\n", static_cast<long long>(e->timestamp), e->channel.c_str(),
                  line.c_str());
    }
  }
  if (summary) {
    for (const auto& [ch, c] : counts) {
      const auto it = table.find(ch);
      std::printf("%-22s %-20s %8ld events %ld undecodable\n", ch.c_str(),
                  it == table.end() ? "(unknown)" : it->second.first, c.first, c.second);
    }
  }
  return status;
}
