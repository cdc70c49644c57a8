// hunter-sim: the MuJoCo hardware-in-the-loop world of the Hunter SE (issue 6).
//
//   hunter-sim course  [--driver D] [--duration S] [--csv PATH] [--log PATH]   headless, fast
//   hunter-sim collect --duration S --log PATH [--world SET]                    dataset run, fast
//   hunter-sim hil --can URI [--imu-link PATH] [--gps-link PATH]
//                  [--lcm URL] [--driver human|replay:CSV|none] [--rc-direct]    real time
//   hunter-sim world --out DIR [--grid M] [--views N]        the world's truth and camera views
// URI: any CanPort backend (open_can_port): socketcan:IFACE or udp:LOCAL:127.0.0.1:PEER.
// Worlds: --world train|val|heldout_location --seed N (config/sim/worlds.yaml; collect's
//         default is --world train, and a seed outside the set is refused), or a course file's
//         fixed layout: --course YAML (the default for course, hil and world).
// Common: --seed N --course YAML --worlds YAML --terrain YAML --vehicle YAML --sensors YAML
//         --scenario YAML --fault SPEC --start X,Y,YAW --csv-every N
//         --realtime / --fast, --recover S (put a rolled-over vehicle back after S seconds)
// Drivers: human (aggressive, loop waypoints, via RC 0x241), collect (random aggressive, training
// terrain only), explore (the same over every terrain type; heldout_location worlds only),
// replay:CSV (joystick track t,throttle,steer), maneuver:DUR:V:STEER,...
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cahsor/sim/probe.hpp"
#include "cahsor/sim/runner.hpp"
#include "cahsor/sim/simulation.hpp"

namespace {

// "X,Y,YAW" (metres, radians).
std::array<double, 3> parse_start(const std::string& s) {
  std::array<double, 3> v{};
  char c1 = 0, c2 = 0;
  std::stringstream ss(s);
  if (!(ss >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',')
    throw std::invalid_argument("--start: expected X,Y,YAW");
  return v;
}

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

[[noreturn]] void usage(const std::string& why) {
  std::cerr
      << "hunter-sim: " << why << "\n"
      << "usage: hunter-sim course|collect|hil|world [--driver "
         "human|collect|explore|replay:CSV|maneuver:SPEC|none]\n"
         "  [--duration S] [--csv PATH] [--csv-every N] [--log PATH] [--seed N]\n"
         "  [--world train|val|heldout_location] [--worlds YAML] [--course YAML]\n"
         "  [--terrain YAML] [--vehicle YAML] [--sensors YAML] [--start X,Y,YAW]\n"
         "  [--scenario YAML] [--fault KIND:TARGET:START:END[:VALUE]]...\n"
         "  [--can socketcan:IFACE|udp:LOCAL:127.0.0.1:PEER] [--imu-link PATH] [--gps-link PATH]\n"
         "  [--lcm URL] [--rc-direct] [--rc-autonomy S] [--realtime|--fast] [--recover S]\n"
         "  [--laps N] [--linger S] [--quiet]\n"
         "  world: --out DIR [--grid M] [--views N]\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  cahsor::sim::RunOptions o;
  bool quiet = false;
  if (argc < 2) usage("no mode");
  o.mode = argv[1];
  if (o.mode != "course" && o.mode != "collect" && o.mode != "hil" && o.mode != "world")
    usage("unknown mode '" + o.mode + "'");
  cahsor::sim::ProbeOptions probe;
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
      else if (a == "--world")
        o.world = val();
      else if (a == "--worlds")
        o.worlds = val();
      else if (a == "--terrain")
        o.terrain = val();
      else if (a == "--start")
        o.start = parse_start(val());
      else if (a == "--csv-every")
        o.csv_every = std::stoi(val());
      else if (a == "--out")
        probe.out = val();
      else if (a == "--grid")
        probe.grid = std::stod(val());
      else if (a == "--views")
        probe.views_per_type = std::stoi(val());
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
      else if (a == "--rc-autonomy")
        o.rc_autonomy_s = std::stod(val());
      else if (a == "--linger")
        o.linger_s = std::stod(val());
      else if (a == "--quiet")
        quiet = true;
      else
        usage("unknown option '" + a + "'");
    } catch (const std::logic_error& e) {
      usage(a + ": bad value (" + e.what() + ")");
    }
  }
  if (o.mode == "hil" && o.can_uri.empty()) usage("hil needs --can");
  if (o.mode == "collect" && o.log.empty()) usage("collect needs --log");
  if (o.mode == "world") {
    if (probe.out.empty()) usage("world needs --out DIR");
    if (!(probe.grid > 0) || probe.views_per_type < 0) usage("--grid > 0, --views >= 0");
    try {
      cahsor::sim::write_world_probe(cahsor::sim::run_config(o), probe);
    } catch (const std::exception& e) {
      std::cerr << "hunter-sim: " << e.what() << "\n";
      return 1;
    }
    return 0;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    const auto r = cahsor::sim::run(o, &g_stop);
    if (!quiet) {
      std::printf(
          "hunter-sim %s (%s seed %llu): sim %.2f s in %.2f s wall, real-time factor %.2f, "
          "resets %d, imu %lld, gps %lld, camera %lld",
          o.mode.c_str(), r.world_set.empty() ? "course" : ("world " + r.world_set).c_str(),
          static_cast<unsigned long long>(r.seed), r.sim_s, r.wall_s, r.real_time_factor(),
          r.resets, static_cast<long long>(r.imu_packets), static_cast<long long>(r.gps_messages),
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
