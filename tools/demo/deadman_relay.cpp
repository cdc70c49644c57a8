// cahsor-demo-relay: the demo's RC operator hand on the deadman switch, as a CAN relay between
// hunter-sim and cahsord (both UDP CAN backend, loopback only).
//
//   cahsor-demo-relay --sim udp:LOCAL:127.0.0.1:SIM_PORT --daemon udp:LOCAL:127.0.0.1:DAEMON_PORT
//                     [--release-s S] [--rearm-s S] [--stats PATH]
//
// Why it exists: cahsord engages only on a rising edge of the deadman (SWA released, then
// pressed), as a real operator does after power-up. hunter-sim's scripted human holds SWA down
// from t = 0 and never lets go, so without this relay the daemon stays READY forever. The relay
// forwards every frame unchanged in both directions, except 0x241 (RC state) during a "release"
// window, where SWA reads up:
//  - the first window opens when the daemon sends its first frame (0x421: it is configured and
//    healthy), i.e. the operator waits for the vehicle to be enabled, then flips the deadman;
//  - later windows (re-arm) open when the human has been pushing the throttle stick for
//    --rearm-s while the daemon sent no non-zero 0x111 (after a controlled stop the daemon needs a
//    new edge again, and an operator would flip the switch).
// It also times every 0x111 the daemon sends (the rate the simulated vehicle sees) and writes
// counts to --stats as JSON on exit.
#include <poll.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"

namespace {

namespace bridge = cahsor::bridge;
namespace hunter = cahsor::bridge::hunter;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "cahsor-demo-relay: %s\n"
               "usage: cahsor-demo-relay --sim URI --daemon URI [--release-s S] [--rearm-s S] "
               "[--stats PATH]\n",
               why.c_str());
  std::exit(2);
}

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Wall clock (what lcm-logger stamps events with), seconds since the epoch.
double wall_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Clock::duration span_of(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::lround(p * static_cast<double>(v.size() - 1)));
  return v[std::min(i, v.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  std::string sim_uri, daemon_uri, stats_path;
  double release_s = 0.5, rearm_s = 2.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--sim")
        sim_uri = val();
      else if (a == "--daemon")
        daemon_uri = val();
      else if (a == "--release-s")
        release_s = std::stod(val());
      else if (a == "--rearm-s")
        rearm_s = std::stod(val());
      else if (a == "--stats")
        stats_path = val();
      else
        usage("unknown option '" + a + "'");
    } catch (const std::logic_error&) {
      usage(a + ": not a number");
    }
  }
  if (sim_uri.empty() || daemon_uri.empty()) usage("needs --sim and --daemon");
  std::unique_ptr<bridge::CanPort> sim, daemon;
  try {
    sim = bridge::open_can_port(sim_uri);
    daemon = bridge::open_can_port(daemon_uri);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cahsor-demo-relay: %s\n", e.what());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  bool daemon_seen = false;
  Clock::time_point release_until{}, last_nonzero_111{}, throttle_since{};
  bool throttle_on = false;
  int releases = 0;
  std::int64_t frames_to_daemon = 0, frames_to_sim = 0, rc_rewritten = 0, send_failed = 0;
  std::map<std::uint32_t, std::int64_t> to_sim_by_id;
  std::vector<double> gaps_111;
  gaps_111.reserve(1 << 16);
  Clock::time_point last_111{}, first_111{};
  std::int64_t n_111 = 0;
  std::vector<double> release_times;
  double first_sim_wall = 0;  // system_clock seconds of the first frame from the simulator

  pollfd fds[2] = {{sim->fd(), POLLIN, 0}, {daemon->fd(), POLLIN, 0}};
  while (!g_stop) {
    if (::poll(fds, 2, 100) < 0) continue;  // EINTR on a signal: the loop condition decides
    const auto now = Clock::now();
    // vehicle -> daemon
    while (auto f = sim->receive(cahsor::Duration::zero())) {
      if (first_sim_wall == 0) {
        // The simulator sends feedback from its first tick: this is its t = 0 on the wall
        // clock, which lcm-logger stamps every telemetry event with.
        first_sim_wall = wall_now();
      }
      bridge::CanFrame frame = f->frame;
      if (!frame.is_error() && frame.id() == 0x241) {
        const auto r = hunter::HunterCodec::decode_frame(frame);
        if (r.ok()) {
          auto rc = std::get<hunter::RcState>(*r.message);
          const bool pushing = std::abs(rc.left_v) > 10;
          if (pushing && !throttle_on) throttle_since = now;
          throttle_on = pushing;
          const bool stuck = daemon_seen && throttle_on && seconds(throttle_since, now) > rearm_s &&
                             seconds(last_nonzero_111, now) > rearm_s;
          if (stuck && now >= release_until + span_of(rearm_s)) {
            release_until = now + span_of(release_s);
            ++releases;
            release_times.push_back(wall_now());
          }
          if (now < release_until) {
            rc.swa = hunter::SwitchPos::Up;
            frame = hunter::HunterCodec::encode(rc).frame;
            ++rc_rewritten;
          }
        }
      }
      // Until the daemon has bound its port the kernel refuses (ECONNREFUSED): not a failure.
      if (daemon->send(frame).ok())
        ++frames_to_daemon;
      else if (daemon_seen)
        ++send_failed;
    }
    // daemon -> vehicle
    while (auto f = daemon->receive(cahsor::Duration::zero())) {
      const bridge::CanFrame& frame = f->frame;
      if (!daemon_seen) {
        daemon_seen = true;  // configured and healthy: the operator flips the deadman now
        release_until = now + span_of(release_s);
        last_nonzero_111 = now;
        ++releases;
        release_times.push_back(wall_now());
      }
      if (!frame.is_error()) {
        ++to_sim_by_id[frame.id()];
        if (frame.id() == 0x111) {
          if (n_111 == 0)
            first_111 = f->rx_time;
          else
            gaps_111.push_back(std::chrono::duration<double>(f->rx_time - last_111).count());
          last_111 = f->rx_time;
          ++n_111;
          const auto r = hunter::HunterCodec::decode_frame(frame);
          if (r.ok()) {
            const auto& m = std::get<hunter::MotionCommand>(*r.message);
            if (m.speed_mps != 0.0) last_nonzero_111 = now;
          }
        }
      }
      if (sim->send(frame).ok())
        ++frames_to_sim;
      else
        ++send_failed;
    }
  }

  const double span = n_111 > 1 ? std::chrono::duration<double>(last_111 - first_111).count() : 0;
  const double rate = span > 0 ? static_cast<double>(n_111 - 1) / span : 0;
  std::fprintf(stderr,
               "cahsor-demo-relay: to daemon %lld, to sim %lld, 0x111 %lld at %.2f Hz, deadman "
               "releases %d (0x241 rewritten %lld), send failures %lld\n",
               static_cast<long long>(frames_to_daemon), static_cast<long long>(frames_to_sim),
               static_cast<long long>(n_111), rate, releases, static_cast<long long>(rc_rewritten),
               static_cast<long long>(send_failed));
  if (!stats_path.empty()) {
    std::ofstream o(stats_path);
    char b[512];
    std::snprintf(
        b, sizeof b,
        "{\n  \"frames_to_daemon\": %lld,\n  \"frames_to_sim\": %lld,\n"
        "  \"send_failed\": %lld,\n  \"rc_frames_rewritten\": %lld,\n"
        "  \"deadman_releases\": %d,\n  \"n_0x111\": %lld,\n  \"rate_0x111_hz\": %.3f,\n"
        "  \"gap_0x111_p50_ms\": %.3f,\n  \"gap_0x111_p99_ms\": %.3f,\n"
        "  \"gap_0x111_max_ms\": %.3f,\n",
        static_cast<long long>(frames_to_daemon), static_cast<long long>(frames_to_sim),
        static_cast<long long>(send_failed), static_cast<long long>(rc_rewritten), releases,
        static_cast<long long>(n_111), rate, percentile(gaps_111, 0.5) * 1e3,
        percentile(gaps_111, 0.99) * 1e3,
        gaps_111.empty() ? 0.0 : *std::max_element(gaps_111.begin(), gaps_111.end()) * 1e3);
    o << b;
    std::snprintf(b, sizeof b, "  \"first_sim_frame_wall_s\": %.6f,\n", first_sim_wall);
    o << b << "  \"release_wall_s\": [";
    for (std::size_t i = 0; i < release_times.size(); ++i) {
      std::snprintf(b, sizeof b, "%s%.6f", i ? ", " : "", release_times[i]);
      o << b;
    }
    o << "],\n  \"to_sim_by_id\": {";
    bool first = true;
    for (const auto& [id, n] : to_sim_by_id) {
      std::snprintf(b, sizeof b, "%s\"0x%03x\": %lld", first ? "" : ", ", id,
                    static_cast<long long>(n));
      o << b;
      first = false;
    }
    o << "}\n}\n";
  }
  return 0;
}
