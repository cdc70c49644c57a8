// cahsor-auth: the operator's side of cahsord's authenticated LCM messages.
//   cahsor-auth keygen FILE
//       writes a new random operator key (64 hex digits, mode 0600); refuses to overwrite
//   cahsor-auth fault-clear --key FILE [--lcm URL] [--channel NAME] [--requester TEXT]
//                           [--wait-ms N]
//       waits for the daemon's epoch (CAHSOR_AUTH), then publishes one authenticated
//       fault_clear_request_t; the daemon's answer is on CAHSOR_SUPERVISOR (FAULT_CLEAR_*)
// Exit codes: 0 done, 1 failed (no epoch, LCM, key), 2 usage.

#include <unistd.h>

#include <cahsor/fault_clear_request_t.hpp>
#include <cstdio>
#include <cstring>
#include <string>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/bridge/clock.hpp"

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: cahsor-auth keygen FILE\n"
               "       cahsor-auth fault-clear --key FILE [--lcm URL] [--channel NAME]\n"
               "                               [--requester TEXT] [--wait-ms N]\n");
  return 2;
}

int fault_clear(int argc, char** argv) {
  std::string key_file, url = "udpm://239.255.76.67:7667?ttl=0", channel = "CAHSOR_FAULT_CLEAR";
  char host[64] = "operator";
  ::gethostname(host, sizeof host - 1);
  std::string requester = host;
  int wait_ms = 3000;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage();
    const std::string v = argv[++i];
    if (a == "--key")
      key_file = v;
    else if (a == "--lcm")
      url = v;
    else if (a == "--channel")
      channel = v;
    else if (a == "--requester")
      requester = v;
    else if (a == "--wait-ms")
      wait_ms = std::stoi(v);
    else
      return usage();
  }
  if (key_file.empty()) return usage();
  const cahsor::bridge::auth::Key key = cahsor::bridge::auth::load_key(key_file);
  cahsor::bridge::auth::AuthLcmPublisher pub(url, key, channel);
  if (!pub.good()) {
    std::fprintf(stderr, "cahsor-auth: cannot open LCM at %s\n", url.c_str());
    return 1;
  }
  if (!pub.wait_for_epoch(wait_ms)) {
    std::fprintf(stderr, "cahsor-auth: no daemon epoch on %s within %d ms (is cahsord running?)\n",
                 cahsor::bridge::auth::kEpochChannel, wait_ms);
    return 1;
  }
  cahsor::fault_clear_request_t m;
  m.t_ns = cahsor::to_ns(cahsor::SteadyClock::instance().now());
  m.requester = requester;
  if (!pub.publish(m)) {
    std::fprintf(stderr, "cahsor-auth: publishing on %s failed\n", channel.c_str());
    return 1;
  }
  std::printf("fault clear requested on %s (epoch %lld, session %lld, counter %lld)\n",
              channel.c_str(), static_cast<long long>(m.epoch), static_cast<long long>(m.session),
              static_cast<long long>(m.counter));
  return 0;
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
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cahsor-auth: %s\n", e.what());
    return 1;
  }
  return usage();
}
