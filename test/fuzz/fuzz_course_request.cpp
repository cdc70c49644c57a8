// libFuzzer: the decode + verify + conversion path of the planner's LCM course requests
// (course_request_t through bridge::auth::verify_lcm, then planner::course_from_lcm, as the
// course receiver calls them) over a sequence of received messages (auth_fuzz.hpp for the input
// layout). Checks: every verdict equals the reference verifier's and is counted once; nothing is
// accepted without the MAC; an accepted, usable request has 1..64 waypoints, every value finite
// and in range, and the Course takes it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "auth_fuzz.hpp"
#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/course_request_t.hpp"
#include "cahsor/daemon/planner/course.hpp"

using namespace cahsor;
using namespace cahsor::fuzz;

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string channel = "CAHSOR_COURSE";
  auth::Verifier verifier(fuzz_key(), channel, kFuzzEpoch);
  ReferenceVerifier ref(channel);
  daemon::planner::Course course({}, 1.0, false);
  for (Record& r : split_records(data, size)) {
    if (r.resign) resign(r.bytes, channel);
    const auto n = static_cast<unsigned>(r.bytes.size());
    course_request_t m;
    const bool decoded = m.decode(r.bytes.data(), 0, static_cast<int>(n)) >= 0;
    const auth::Verdict expect = ref.judge(decoded, r.bytes, m.epoch, m.session, m.counter);

    const auth::AuthCounters before = verifier.counters();
    course_request_t got;
    const auth::Verdict v = auth::verify_lcm(verifier, r.bytes.data(), n, got);
    check(v == expect);
    check(counted(before, verifier.counters()) == v);
    if (v != auth::Verdict::kOk) continue;
    daemon::planner::CourseRequest req;
    if (daemon::planner::course_from_lcm(got, MonoTime{}, req) != nullptr) continue;
    check(req.count >= 1 && req.count <= daemon::planner::CourseRequest::kMaxWaypoints);
    for (int i = 0; i < req.count; ++i) {
      const daemon::Waypoint& w = req.waypoints[i];
      check(std::isfinite(w.x_m) && std::isfinite(w.y_m) && std::isfinite(w.lat_deg) &&
            std::isfinite(w.lon_deg));
      check(std::abs(w.lat_deg) <= 90.0 && std::abs(w.lon_deg) <= 180.0);
    }
    check(course.assign(req.waypoints, req.count, req.loop));
    course.resolve(30.0, -97.0);
    check(course.ready() && course.size() == req.count);
  }
  return 0;
}
