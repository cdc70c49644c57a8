// hunter-sim: the MuJoCo hardware-in-the-loop world of the Hunter SE (issue 6).
//
//   hunter-sim course  [--driver D] [--duration S] [--csv PATH] [--log PATH]   headless, fast
//   hunter-sim collect --duration S --log PATH                                  dataset run, fast
//   hunter-sim hil --can URI [--imu-link PATH] [--gps-link PATH]
//                  [--lcm URL] [--driver human|replay:CSV|none] [--rc-direct]    real time
// URI: any CanPort backend (open_can_port): socketcan:IFACE or udp:LOCAL:127.0.0.1:PEER.
// Common: --seed N --course YAML --vehicle YAML --sensors YAML --scenario YAML --fault SPEC
//         --realtime / --fast, --recover S (put a rolled-over vehicle back after S seconds)
// Drivers: human (aggressive, loop waypoints, via RC 0x241), collect (random aggressive, training
// terrain only), replay:CSV (joystick track t,throttle,steer), maneuver:DUR:V:STEER,...
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>

#include "cahsor/sim/runner.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

[[noreturn]] void usage(const std::string& why) {
  std::cerr
      << "hunter-sim: " << why << "\n"
      << "usage: hunter-sim course|collect|hil [--driver "
         "human|collect|replay:CSV|maneuver:SPEC|none]\n"
         "  [--duration S] [--csv PATH] [--log PATH] [--seed N] [--course YAML] [--vehicle YAML]\n"
         "  [--sensors YAML] [--scenario YAML] [--fault KIND:TARGET:START:END[:VALUE]]...\n"
         "  [--can socketcan:IFACE|udp:LOCAL:127.0.0.1:PEER] [--imu-link PATH] [--gps-link PATH]\n"
         "  [--lcm URL] [--rc-direct] [--realtime|--fast] [--recover S] [--laps N] [--quiet]\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  cahsor::sim::RunOptions o;
  bool quiet = false;
  if (argc < 2) usage("no mode");
  o.mode = argv[1];
  if (o.mode != "course" && o.mode != "collect" && o.mode != "hil")
    usage("unknown mode '" + o.mode + "'");
  if (o.mode == "collect") o.driver = "collect";
  if (o.mode == "hil") o.realtime = true;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--driver")
        o.driver = val();
      else if (a == "--duration")
        o.duration = std::stod(val());
      else if (a == "--csv")
        o.csv = val();
      else if (a == "--log")
        o.log = val();
      else if (a == "--seed")
        o.seed = std::stoull(val());
      else if (a == "--course")
        o.course = val();
      else if (a == "--vehicle")
        o.vehicle = val();
      else if (a == "--sensors")
        o.sensors = val();
      else if (a == "--scenario")
        o.scenario = val();
      else if (a == "--fault")
        o.faults.push_back(val());
      else if (a == "--can")
        o.can_uri = val();
      else if (a == "--imu-link")
        o.imu_link = val();
      else if (a == "--gps-link")
        o.gps_link = val();
      else if (a == "--lcm")
        o.lcm_url = val();
      else if (a == "--rc-direct")
        o.rc_direct = true;
      else if (a == "--realtime")
        o.realtime = true;
      else if (a == "--fast")
        o.realtime = false;
      else if (a == "--recover")
        o.recover_s = std::stod(val());
      else if (a == "--laps")
        o.laps = std::stoi(val());
      else if (a == "--quiet")
        quiet = true;
      else
        usage("unknown option '" + a + "'");
    } catch (const std::logic_error&) {
      usage(a + ": not a number");
    }
  }
  if (o.mode == "hil" && o.can_uri.empty()) usage("hil needs --can");
  if (o.mode == "collect" && o.log.empty()) usage("collect needs --log");
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    const auto r = cahsor::sim::run(o, &g_stop);
    if (!quiet) {
      std::printf(
          "hunter-sim %s: sim %.2f s in %.2f s wall, real-time factor %.2f, resets %d, imu %lld, "
          "gps %lld, camera %lld",
          o.mode.c_str(), r.sim_s, r.wall_s, r.real_time_factor(), r.resets,
          static_cast<long long>(r.imu_packets), static_cast<long long>(r.gps_messages),
          static_cast<long long>(r.camera_frames));
      if (!o.log.empty()) {
        std::printf(", log %llu events %.1f MB", static_cast<unsigned long long>(r.log_events),
                    static_cast<double>(r.log_bytes) / 1e6);
      }
      if (!o.imu_link.empty() || !o.gps_link.empty()) {
        std::printf(", serial bytes undrained %llu",
                    static_cast<unsigned long long>(r.serial_bytes_dropped));
      }
      if (!o.can_uri.empty()) {
        std::printf(", can rx %lld tx %lld", static_cast<long long>(r.can_rx),
                    static_cast<long long>(r.can_tx));
      }
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::cerr << "hunter-sim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
