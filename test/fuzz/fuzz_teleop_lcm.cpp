// libFuzzer: the LCM teleop receiver (human::TeleopReceiver: teleop_cmd_t decode, HMAC-SHA256,
// epoch / session / counter checks, value limits) over a sequence of received messages
// (auth_fuzz.hpp for the input layout). Checks: every verdict equals the reference verifier's and
// is counted once; an accepted command is stamped with its reception time, numbered 1, 2, 3, ...,
// carries the message's deadman bit and finite values within the configured limits (the message's
// own values where they were already within them); nothing is accepted without the MAC.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "auth_fuzz.hpp"
#include "cahsor/bridge/human/teleop_lcm.hpp"
#include "cahsor/teleop_cmd_t.hpp"

using namespace cahsor;
using namespace cahsor::fuzz;

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  bridge::human::TeleopConfig cfg;
  cfg.enabled = true;
  cfg.key = fuzz_key();
  cfg.epoch = kFuzzEpoch;
  bridge::human::TeleopReceiver rx(cfg);
  ReferenceVerifier ref(cfg.channel);
  std::uint64_t accepted = 0;
  std::int64_t t_ns = 1'000'000'000;
  for (Record& r : split_records(data, size)) {
    if (r.resign) resign(r.bytes, cfg.channel);
    const auto n = static_cast<unsigned>(r.bytes.size());
    teleop_cmd_t m;
    const bool decoded = m.decode(r.bytes.data(), 0, static_cast<int>(n)) >= 0;
    const auth::Verdict expect = ref.judge(decoded, r.bytes, m.epoch, m.session, m.counter);

    const auth::AuthCounters before = rx.auth_counters();
    const bridge::human::TeleopCounters tc_before = rx.counters();
    t_ns += 20'000'000;
    const MonoTime now = from_ns(t_ns);
    const auto cmd = rx.handle(r.bytes.data(), n, now);
    check(counted(before, rx.auth_counters()) == expect);
    check(cmd.has_value() == (expect == auth::Verdict::kOk));
    if (!cmd) {
      check(rx.counters().received == tc_before.received);
      continue;
    }
    ++accepted;
    check(rx.counters().received == accepted);
    check(cmd->stamp == now && cmd->seq == accepted);
    check(cmd->source == bridge::human::HumanSource::kLcm);
    check(cmd->enabled == (m.enabled != 0));  // LCM booleans are bytes: any non-zero is true
    for (const auto& [got, sent, lim] :
         {std::tuple{cmd->speed_mps, m.speed_mps, cfg.max_speed_mps},
          std::tuple{cmd->steer_rad, m.steering_rad, cfg.max_steer_rad}}) {
      check(std::isfinite(got) && std::fabs(got) <= lim);
      if (std::isfinite(sent) && std::fabs(sent) <= lim) check(got == sent);
    }
    const std::uint64_t clamps = rx.counters().clamped - tc_before.clamped;
    const auto out_of_range = [](double v, double lim) { return !(std::fabs(v) <= lim); };
    check(clamps ==
          static_cast<std::uint64_t>(out_of_range(m.speed_mps, cfg.max_speed_mps)) +
              static_cast<std::uint64_t>(out_of_range(m.steering_rad, cfg.max_steer_rad)));
  }
  return 0;
}
