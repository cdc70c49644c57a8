// cahsor-auth: the operator's side of cahsord's authenticated LCM messages.
//   cahsor-auth keygen FILE
//       writes a new random operator key (64 hex digits, mode 0600); refuses to overwrite
//   cahsor-auth fault-clear --key FILE [--lcm URL] [--channel NAME] [--requester TEXT]
//                           [--wait-ms N]
//       waits for the daemon's epoch (CAHSOR_AUTH), then publishes one authenticated
//       fault_clear_request_t; the daemon's answer is on CAHSOR_SUPERVISOR (FAULT_CLEAR_*)
//   cahsor-auth course --key FILE [--lcm URL] [--channel NAME] [--requester TEXT] [--wait-ms N]
//                      [--loop] WAYPOINT...
//       the same for one course_request_t: the planner's new waypoint course (autonomous mode),
//       each WAYPOINT "x,y" (local ENU, m) or "geo:lat,lon" (degrees); the daemon logs whether it
//       took it and CAHSOR_PLAN shows the target
// Exit codes: 0 done, 1 failed (no epoch, LCM, key), 2 usage.

#include <unistd.h>

#include <cahsor/course_request_t.hpp>
#include <cahsor/fault_clear_request_t.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/bridge/clock.hpp"

namespace {

int usage() {
  std::fprintf(
      stderr,
      "usage: cahsor-auth keygen FILE\n"
      "       cahsor-auth fault-clear --key FILE [--lcm URL] [--channel NAME]\n"
      "                               [--requester TEXT] [--wait-ms N]\n"
      "       cahsor-auth course --key FILE [--lcm URL] [--channel NAME] [--requester TEXT]\n"
      "                          [--wait-ms N] [--loop] x,y|geo:lat,lon ...\n");
  return 2;
}

struct Sender {
  std::string key_file, url = "udpm://239.255.76.67:7667?ttl=0", channel;
  std::string requester;
  int wait_ms = 3000;
  bool loop = false;
  std::vector<std::string> rest;  // positional arguments
};

// The options both senders take; false on a usage error.
bool parse_sender(int argc, char** argv, Sender& s) {
  char host[64] = "operator";
  ::gethostname(host, sizeof host - 1);
  s.requester = host;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--loop") {
      s.loop = true;
      continue;
    }
    if (a.rfind("--", 0) != 0) {
      s.rest.push_back(a);
      continue;
    }
    if (i + 1 >= argc) return false;
    const std::string v = argv[++i];
    if (a == "--key")
      s.key_file = v;
    else if (a == "--lcm")
      s.url = v;
    else if (a == "--channel")
      s.channel = v;
    else if (a == "--requester")
      s.requester = v;
    else if (a == "--wait-ms")
      s.wait_ms = std::stoi(v);
    else
      return false;
  }
  return !s.key_file.empty();
}

// Waits for the daemon's epoch, signs and publishes m; prints what it did.
template <class Msg>
int send(const Sender& s, Msg& m, const char* what) {
  const cahsor::bridge::auth::Key key = cahsor::bridge::auth::load_key(s.key_file);
  cahsor::bridge::auth::AuthLcmPublisher pub(s.url, key, s.channel);
  if (!pub.good()) {
    std::fprintf(stderr, "cahsor-auth: cannot open LCM at %s\n", s.url.c_str());
    return 1;
  }
  if (!pub.wait_for_epoch(s.wait_ms)) {
    std::fprintf(stderr, "cahsor-auth: no daemon epoch on %s within %d ms (is cahsord running?)\n",
                 cahsor::bridge::auth::kEpochChannel, s.wait_ms);
    return 1;
  }
  m.t_ns = cahsor::to_ns(cahsor::SteadyClock::instance().now());
  m.requester = s.requester;
  if (!pub.publish(m)) {
    std::fprintf(stderr, "cahsor-auth: publishing on %s failed\n", s.channel.c_str());
    return 1;
  }
  std::printf("%s sent on %s (epoch %lld, session %lld, counter %lld)\n", what, s.channel.c_str(),
              static_cast<long long>(m.epoch), static_cast<long long>(m.session),
              static_cast<long long>(m.counter));
  return 0;
}

int fault_clear(int argc, char** argv) {
  Sender s;
  s.channel = "CAHSOR_FAULT_CLEAR";
  if (!parse_sender(argc, argv, s) || !s.rest.empty() || s.loop) return usage();
  cahsor::fault_clear_request_t m;
  return send(s, m, "fault clear request");
}

// "x,y" (ENU) or "geo:lat,lon"; false when it is neither.
bool parse_waypoint(const std::string& text, cahsor::course_waypoint_t& w) {
  const bool geo = text.rfind("geo:", 0) == 0;
  const std::string t = geo ? text.substr(4) : text;
  const auto comma = t.find(',');
  if (comma == std::string::npos) return false;
  char* end = nullptr;
  const double a = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + comma) return false;
  const char* b_text = t.c_str() + comma + 1;
  const double b = std::strtod(b_text, &end);
  if (end == b_text || *end != '\0') return false;
  w = cahsor::course_waypoint_t{};
  w.geodetic = geo;
  (geo ? w.lat_deg : w.x_m) = a;
  (geo ? w.lon_deg : w.y_m) = b;
  return true;
}

int course(int argc, char** argv) {
  Sender s;
  s.channel = "CAHSOR_COURSE";
  if (!parse_sender(argc, argv, s) || s.rest.empty()) return usage();
  cahsor::course_request_t m;
  m.loop = s.loop;
  for (const std::string& text : s.rest) {
    cahsor::course_waypoint_t w;
    if (!parse_waypoint(text, w)) {
      std::fprintf(stderr, "cahsor-auth: '%s' is not x,y or geo:lat,lon\n", text.c_str());
      return 2;
    }
    m.waypoints.push_back(w);
  }
  m.num_waypoints = static_cast<std::int32_t>(m.waypoints.size());
  return send(s, m, "course");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string cmd = argv[1];
  try {
    if (cmd == "keygen" && argc == 3) {
      cahsor::bridge::auth::write_key(argv[2]);
      std::printf("%s: new operator key (mode 0600); give cahsord the same file (auth.key_file)\n",
                  argv[2]);
      return 0;
    }
    if (cmd == "fault-clear") return fault_clear(argc, argv);
    if (cmd == "course") return course(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cahsor-auth: %s\n", e.what());
    return 1;
  }
  return usage();
}
