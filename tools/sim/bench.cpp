// hunter-sim-bench: real-time factors of the simulator (issue 6). Prints figures, asserts nothing.
//   hunter-sim-bench [SECONDS]          (default 60 s of simulated time per case)
// Run inside tools/netns-run: the HIL cases open UDP (CAN) and LCM (camera) on loopback.
// Cases:
//   collect    data collection, no daemon: physics + IMU/GPS/camera models + LCM log file
//   physics    the same driver without sensors or log (the physics alone)
//   hil-fast   HIL with every protocol live (CAN over UDP to a peer, WitMotion + u-blox ptys,
//              JPEG camera on LCM), unpaced: how much faster than real time the HIL loop could go
//   hil-rt     the same paced at real time: the CPU share it takes
// RTF = simulated seconds / wall seconds; cpu-RTF = simulated seconds / process CPU seconds
// (less sensitive to other load on a shared machine).
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/sim/runner.hpp"

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

void report(const char* name, const cahsor::sim::RunOptions& o) {
  const double c0 = cpu_seconds();
  const auto r = cahsor::sim::run(o);
  const double cpu = cpu_seconds() - c0;
  std::printf(
      "%-9s sim %6.1f s  wall %6.2f s  RTF %6.2f  cpu %6.2f s  cpu-RTF %6.2f  cpu share %5.1f %%",
      name, r.sim_s, r.wall_s, r.real_time_factor(), cpu, cpu > 0 ? r.sim_s / cpu : 0.0,
      100.0 * cpu / r.wall_s);
  if (r.log_bytes > 0) {
    std::printf("  log %.2f MB/min (%llu events)",
                static_cast<double>(r.log_bytes) / 1e6 / (r.sim_s / 60.0),
                static_cast<unsigned long long>(r.log_events));
  }
  if (r.can_tx > 0) std::printf("  can tx %lld", static_cast<long long>(r.can_tx));
  std::printf("  imu %lld gps %lld camera %lld\n", static_cast<long long>(r.imu_packets),
              static_cast<long long>(r.gps_messages), static_cast<long long>(r.camera_frames));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const double secs = argc > 1 ? std::atof(argv[1]) : 60.0;
  const std::string dir = "/tmp/hunter-sim-bench-" + std::to_string(getpid());
  if (std::system(("mkdir -p " + dir).c_str()) != 0) return 1;
  try {
    cahsor::sim::RunOptions collect;
    collect.mode = "course";
    collect.driver = "collect";
    collect.duration = secs;
    collect.log = dir + "/collect.lcmlog";
    report("collect", collect);
    collect.log.clear();
    report("physics", collect);

    // A peer on the other end of the CAN link, draining what the simulator sends.
    auto peer = cahsor::bridge::open_can_port("udp:22001:127.0.0.1:22000");
    std::atomic<bool> stop{false};
    std::thread drain([&] {
      while (!stop)
        peer->receive(std::chrono::milliseconds(20));
    });
    cahsor::sim::RunOptions hil;
    hil.mode = "hil";
    hil.driver = "human";
    hil.laps = 1000;
    hil.duration = secs;
    hil.can_uri = "udp:22000:127.0.0.1:22001";
    hil.imu_link = dir + "/imu";
    hil.gps_link = dir + "/gps";
    hil.lcm_url = "udpm://239.255.76.67:7667?ttl=0";
    hil.realtime = false;
    report("hil-fast", hil);
    hil.realtime = true;
    hil.duration = std::min(secs, 20.0);
    report("hil-rt", hil);
    stop = true;
    drain.join();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hunter-sim-bench: %s\n", e.what());
    return 1;
  }
  return std::system(("rm -rf " + dir).c_str()) == 0 ? 0 : 1;
}
