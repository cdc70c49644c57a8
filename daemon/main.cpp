// cahsord: the onboard controller of the AgileX Hunter SE.
//   cahsord --config config/vehicle.yaml [--set key=value]... [--can URI] [--imu DEV] [--gps DEV]
//           [--human rc|gamepad|lcm] [--lcm-url URL] [--check]
// Exit codes: 0 stopped by signal, 1 start-up failed (CAN port, device), 2 usage/configuration.

#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/daemon.hpp"

namespace {
void usage() {
  std::fprintf(
      stderr,
      "usage: cahsord --config FILE [--set KEY=VALUE]... [--can URI] [--imu DEVICE]\n"
      "               [--gps DEVICE] [--human rc|gamepad|lcm] [--lcm-url URL] [--check]\n"
      "  --set KEY=VALUE   override one configuration key (dotted, e.g. "
      "limits.max_speed_fwd_mps=1)\n"
      "  --can URI         same as --set can.uri=URI (socketcan:can0 | udp:LOCAL:HOST:PORT)\n"
      "  --check           validate the configuration and exit\n");
}
}  // namespace

int main(int argc, char** argv) {
  std::string config;
  std::vector<std::string> overrides;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* opt) -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "cahsord: %s needs a value\n", opt);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--config")
      config = value("--config");
    else if (a == "--set")
      overrides.push_back(value("--set"));
    else if (a == "--can")
      overrides.push_back("can.uri=" + value("--can"));
    else if (a == "--imu")
      overrides.push_back("imu.device=" + value("--imu"));
    else if (a == "--gps")
      overrides.push_back("gps.device=" + value("--gps"));
    else if (a == "--human")
      overrides.push_back("human.source=" + value("--human"));
    else if (a == "--lcm-url")
      overrides.push_back("telemetry.lcm_url=" + value("--lcm-url"));
    else if (a == "--check")
      check = true;
    else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "cahsord: unknown argument '%s'\n", a.c_str());
      usage();
      return 2;
    }
  }
  if (config.empty()) {
    usage();
    return 2;
  }
  cahsor::daemon::DaemonConfig cfg;
  try {
    cfg = cahsor::daemon::load_config(config, overrides);
  } catch (const cahsor::daemon::ConfigError& e) {
    std::fprintf(stderr, "cahsord: configuration error: %s\n", e.what());
    return 2;
  }
  if (check) {
    std::printf("%s: ok\n", config.c_str());
    return 0;
  }
  try {
    // The composition root's inputs: the stop signals blocked before anything can start a thread,
    // then the CAN port, the steady clock and its pacer, handed to the daemon.
    cahsor::daemon::block_stop_signals();
    const std::unique_ptr<cahsor::bridge::CanPort> port =
        cahsor::bridge::open_can_port(cfg.can_uri);
    cahsor::daemon::Daemon d(std::move(cfg), *port, cahsor::SteadyClock::instance(),
                             cahsor::daemon::SteadyPacer::instance());
    return d.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cahsord: start-up failed: %s\n", e.what());
    return 1;
  }
}
