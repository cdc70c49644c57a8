// libFuzzer: the decode + verify path of the daemon's LCM fault-clear requests
// (fault_clear_request_t through bridge::auth::verify_lcm, as FaultClearReceiver::on_message
// calls it) over a sequence of received messages (auth_fuzz.hpp for the input layout). Checks:
// every verdict equals the reference verifier's and is counted once; an accepted request decoded
// in full (its requester string inside the message); nothing is accepted without the MAC.
#include <cstddef>
#include <cstdint>
#include <string>

#include "auth_fuzz.hpp"
#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/fault_clear_request_t.hpp"

using namespace cahsor;
using namespace cahsor::fuzz;

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string channel = "CAHSOR_FAULT_CLEAR";
  auth::Verifier verifier(fuzz_key(), channel, kFuzzEpoch);
  ReferenceVerifier ref(channel);
  for (Record& r : split_records(data, size)) {
    if (r.resign) resign(r.bytes, channel);
    const auto n = static_cast<unsigned>(r.bytes.size());
    fault_clear_request_t m;
    const bool decoded = m.decode(r.bytes.data(), 0, static_cast<int>(n)) >= 0;
    const auth::Verdict expect = ref.judge(decoded, r.bytes, m.epoch, m.session, m.counter);

    const auth::AuthCounters before = verifier.counters();
    fault_clear_request_t got;
    const auth::Verdict v = auth::verify_lcm(verifier, r.bytes.data(), n, got);
    check(v == expect);
    check(counted(before, verifier.counters()) == v);
    if (v != auth::Verdict::kOk) continue;
    check(got.requester == m.requester && got.requester.size() < n);
    check(got.epoch == kFuzzEpoch && got.session == m.session && got.counter == m.counter);
  }
  return 0;
}
