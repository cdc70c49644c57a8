#pragma once
// The LCM course receiver, the writer of ch.course_request: operator courses on
// planner.course_channel (course_request_t), each authenticated under the operator key and this
// run's epoch (replays and forgeries are refused and logged) and checked (planner::course_from_lcm:
// 1..64 waypoints, finite, in range), become one CourseRequest each; the planner replaces its
// course with it. Runs in its own light thread; not a hot path (LCM decoding allocates).

#include <cstdint>
#include <memory>

#include "cahsor/daemon/auth_context.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/thread_runner.hpp"

namespace cahsor::daemon {

class CourseReceiver {
 public:
  // Subscribes when planner.course_channel is set and the key is loaded; a failure (LCM cannot
  // be opened or cannot receive) is logged with the URL and the channel, and nothing is accepted.
  CourseReceiver(const DaemonConfig& cfg, const AuthContext& auth, Channels& ch, const Clock& clock,
                 Pacer& pacer);
  ~CourseReceiver();
  CourseReceiver(const CourseReceiver&) = delete;
  CourseReceiver& operator=(const CourseReceiver&) = delete;

  bool listening() const;
  // Handles the requests arriving within timeout_ms (waits that long when not listening).
  void step(int timeout_ms);
  // One message as received on the channel: true when it was authentic, usable and became a
  // CourseRequest.
  bool on_message(const void* data, unsigned size);
  std::int64_t accepted() const { return accepted_; }
  std::int64_t refused() const { return refused_; }

 private:
  struct Lcm;
  const DaemonConfig& cfg_;
  Channels& ch_;
  const Clock& clock_;
  Pacer& pacer_;
  std::unique_ptr<bridge::auth::Verifier> verifier_;
  std::unique_ptr<Lcm> lcm_;
  std::int64_t accepted_ = 0, refused_ = 0;
};

}  // namespace cahsor::daemon
