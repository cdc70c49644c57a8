// One row's recording -> Result. Every time is a t_ns of the messages themselves: CLOCK_MONOTONIC
// of the host, taken by the daemon (its ticks, its supervisor) and by hunter-sim (the injection,
// sim_fault_event_t), so the latencies are the daemon's and not LCM's or the logger's.

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cahsor/can_frame_batch_t.hpp>
#include <cahsor/filtered_command_t.hpp>
#include <cahsor/human_command_t.hpp>
#include <cahsor/imu_sample_t.hpp>
#include <cahsor/reason_t.hpp>
#include <cahsor/sim_fault_event_t.hpp>
#include <cahsor/supervisor_state_t.hpp>
#include <cahsor/thread_health_t.hpp>
#include <cahsor/vehicle_state_t.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "cahsor/daemon/reasons.hpp"
#include "matrix.hpp"

namespace cahsor::fault_matrix {

namespace {

constexpr double kStandstill = 0.05;             // limits.standstill_mps
constexpr std::int64_t kFreshNs = 100'000'000;   // motion feedback this recent counts as measured
constexpr std::int64_t kSettleNs = 500'000'000;  // after the fault ends: still its consequences

struct Tick {
  std::int64_t t, tick;
  std::int8_t state;
  double out, cap;
  bool sent;
  double v;            // measured speed, the newest vehicle_state_t before this tick's record
  std::int64_t v_age;  // how old that measurement was
};
struct Sup {
  std::int64_t t, flags, transitions;
  std::int8_t state;
  std::int16_t reason;
  std::string text;
};

struct Recording {
  std::vector<Tick> ticks;
  std::vector<Sup> sups;
  std::int64_t inject = -1, end = -1;
  std::size_t vehicle_msgs = 0;
  std::vector<std::pair<std::int64_t, std::int64_t>> count_faults;  // (t, 0x211 + 0x241 faults)
  double v = 0;
  std::int64_t motion_t = 0;
  // completeness
  std::int64_t human_gaps = 0, imu_gaps = 0, last_human = -1, last_imu = -1;
  std::map<std::int8_t, std::pair<std::int64_t, std::int64_t>> can_dropped;  // first, last
  std::int64_t health_first_drops = -1, health_last_drops = 0, publish_failed_first = -1,
               publish_failed_last = 0;
  std::size_t undecodable = 0;
};

template <typename T>
bool decode(const lcm::LogEvent& e, T& m) {
  return m.decode(e.data, 0, e.datalen) == e.datalen;
}

void count_gap(std::int64_t seq, std::int64_t& last, std::int64_t& gaps) {
  if (last >= 0 && seq != last + 1) ++gaps;
  last = seq;
}

bool read(const std::string& path, Recording& r) {
  lcm::LogFile log(path, "r");
  if (!log.good()) return false;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    const std::string& ch = e->channel;
    bool ok = true;
    if (ch == "CAHSOR_CMD") {
      cahsor::filtered_command_t m{};
      if ((ok = decode(*e, m)))
        r.ticks.push_back({m.t_ns, m.tick, m.state, m.out_speed_mps, m.speed_cap_mps,
                           m.frame_sent != 0, r.v, r.motion_t ? m.t_ns - r.motion_t : INT64_MAX});
    } else if (ch == "CAHSOR_SUPERVISOR") {
      cahsor::supervisor_state_t m{};
      if ((ok = decode(*e, m)))
        r.sups.push_back({m.t_ns, m.flags, m.transitions, m.state, m.reason.code, m.reason.text});
    } else if (ch == "CAHSOR_VEHICLE_STATE") {
      cahsor::vehicle_state_t m{};
      if ((ok = decode(*e, m))) {
        ++r.vehicle_msgs;
        r.count_faults.emplace_back(m.t_ns, m.system_count_faults + m.rc_count_faults);
        if (m.motion_t_ns != 0) {
          r.v = m.linear_velocity_mps;
          r.motion_t = m.motion_t_ns;
        }
      }
    } else if (ch == "CAHSOR_SIM_FAULT") {
      cahsor::sim_fault_event_t m{};
      if ((ok = decode(*e, m))) {
        if (m.active && r.inject < 0) r.inject = m.t_ns;
        if (!m.active && r.end < 0) r.end = m.t_ns;
      }
    } else if (ch == "CAHSOR_HUMAN_CMD") {
      cahsor::human_command_t m{};
      if ((ok = decode(*e, m))) count_gap(m.seq, r.last_human, r.human_gaps);
    } else if (ch == "CAHSOR_IMU") {
      cahsor::imu_sample_t m{};
      if ((ok = decode(*e, m))) count_gap(m.seq, r.last_imu, r.imu_gaps);
    } else if (ch == "CAHSOR_CAN_RX" || ch == "CAHSOR_CAN_TX") {
      cahsor::can_frame_batch_t m{};
      if ((ok = decode(*e, m))) {
        auto [it, fresh] = r.can_dropped.try_emplace(m.direction, m.dropped, m.dropped);
        if (!fresh) it->second.second = m.dropped;
      }
    } else if (ch == "CAHSOR_HEALTH") {
      cahsor::thread_health_t m{};
      if ((ok = decode(*e, m))) {
        std::int64_t drops = 0;
        for (const auto& q : m.queues)
          drops += q.dropped;
        if (r.health_first_drops < 0) {
          r.health_first_drops = drops;
          r.publish_failed_first = m.lcm_publish_failed;
        }
        r.health_last_drops = drops;
        r.publish_failed_last = m.lcm_publish_failed;
      }
    }
    if (!ok) ++r.undecodable;
  }
  return true;
}

bool has_flag(std::int64_t flags, std::int16_t code) {
  return code >= 20 && ((flags >> (code - 20)) & 1) != 0;
}

std::string flag_names(std::int64_t flags) {
  std::string s;
  for (std::int16_t c = 20; c < 60; ++c) {
    if (has_flag(flags, c)) s.append(s.empty() ? "" : "+").append(reason_name(c));
  }
  return s.empty() ? "none" : s;
}

double ms(std::int64_t from, std::int64_t to) {
  return static_cast<double>(to - from) / 1e6;
}

// Completeness: every control tick recorded once (CMD and VEHICLE_STATE), no supervisor
// transition without its message, every human and IMU sample, no ring or publish drops.
void completeness(const Recording& r, const Row& row, Result& out) {
  std::int64_t tick_gaps = 0, sup_gaps = 0;
  for (std::size_t i = 1; i < r.ticks.size(); ++i)
    tick_gaps += r.ticks[i].tick != r.ticks[i - 1].tick + 1;
  for (std::size_t i = 1; i < r.sups.size(); ++i)
    sup_gaps += r.sups[i].transitions > r.sups[i - 1].transitions + 1;
  std::int64_t can_drops = 0;
  for (const auto& [dir, fl] : r.can_dropped)
    can_drops += fl.second - fl.first;
  const std::int64_t ring_drops =
      r.health_first_drops < 0 ? 0 : r.health_last_drops - r.health_first_drops;
  const std::int64_t pub_failed =
      r.publish_failed_first < 0 ? 0 : r.publish_failed_last - r.publish_failed_first;
  const auto veh_diff =
      static_cast<std::int64_t>(r.vehicle_msgs) - static_cast<std::int64_t>(r.ticks.size());
  // An unplugged IMU starts a new parser stream when it is back: one gap is the replug.
  const bool imu_replug = !row.faults.empty() && row.faults[0].rfind("unplug:imu", 0) == 0;
  const std::int64_t imu_gaps = std::max<std::int64_t>(0, r.imu_gaps - (imu_replug ? 1 : 0));
  char b[256];
  std::snprintf(b, sizeof b,
                "ticks %zu gaps %lld, vehicle %+lld, supervisor gaps %lld, human gaps %lld, imu "
                "gaps %lld, can drops %lld, ring drops %lld, publish failed %lld, undecodable %zu",
                r.ticks.size(), static_cast<long long>(tick_gaps), static_cast<long long>(veh_diff),
                static_cast<long long>(sup_gaps), static_cast<long long>(r.human_gaps),
                static_cast<long long>(imu_gaps), static_cast<long long>(can_drops),
                static_cast<long long>(ring_drops), static_cast<long long>(pub_failed),
                r.undecodable);
  out.completeness = b;
  out.complete = !r.ticks.empty() && tick_gaps == 0 && std::llabs(veh_diff) <= 2 && sup_gaps == 0 &&
                 r.human_gaps == 0 && imu_gaps == 0 && can_drops == 0 && ring_drops == 0 &&
                 pub_failed == 0 && r.undecodable == 0 && r.end > r.inject;
  // Where a message went missing: the daemon counts what its rings refused and what LCM would
  // not send; a sequence gap with neither was lost on the way to the logger's file.
  const bool gaps = tick_gaps + sup_gaps + r.human_gaps + imu_gaps > 0 || std::llabs(veh_diff) > 2;
  out.loss_after_publish = gaps && ring_drops == 0 && pub_failed == 0 && can_drops == 0;
}

void note(Result& out, const std::string& s) {
  out.notes += (out.notes.empty() ? "" : "; ") + s;
}

// kIgnoreCount: the 0x211/0x241 rolling-count faults of vehicle_state_t must rise between the
// injection and the settling time after the fault.
void count_rise(const Recording& r, std::int64_t settle, Result& out) {
  std::int64_t before = -1, after = -1;
  for (const auto& [t, n] : r.count_faults) {
    if (t <= r.inject) before = n;
    if (t <= settle) after = n;
  }
  if (before < 0 || after < 0) {
    out.counter = "no vehicle_state_t around the fault";
    out.pass = false;
    return;
  }
  out.counter =
      "0x211+0x241 count faults " + std::to_string(before) + " -> " + std::to_string(after);
  note(out, out.counter);
  if (after <= before) {
    note(out, "the rolling-count fault counters did not rise");
    out.pass = false;
  }
}

// CONTROLLED_STOP / FAULT: the transition with the row's reason, a command that never rises,
// zero at measured standstill.
void stop_reaction(const Recording& r, const Row& row, std::int64_t det, Result& out) {
  // The stop the detection led to: the first supervisor message in a stop state from then on.
  const Sup* entry = nullptr;
  for (const auto& s : r.sups) {
    if (s.t >= det && (s.state == cahsor::supervisor_state_t::STATE_CONTROLLED_STOP ||
                       s.state == cahsor::supervisor_state_t::STATE_FAULT)) {
      entry = &s;
      break;
    }
  }
  if (entry == nullptr || entry->t > r.end + kSettleNs) {
    note(out, "never stopped");
    return;
  }
  out.reason = entry->reason;
  out.reason_text = entry->text;
  std::int64_t react = -1, safe = -1;
  double prev = INFINITY;
  bool rose = false;
  for (const auto& k : r.ticks) {
    if (k.t < det) continue;
    if (react < 0 && k.state == entry->state) react = k.t;
    if (react < 0) continue;
    const double c = k.sent ? std::abs(k.out) : 0.0;
    if (safe < 0 && c > prev + 1e-6) rose = true;
    prev = c;
    if (safe < 0 && c == 0.0 && std::abs(k.v) <= kStandstill && k.v_age <= kFreshNs) safe = k.t;
  }
  if (react >= 0) out.react_ms = ms(r.inject, react);
  if (safe >= 0) out.safe_ms = ms(r.inject, safe);
  if (rose) note(out, "the command rose during the stop");
  if (safe < 0) note(out, "no zero command at measured standstill");
  const bool right = entry->state == row.state && out.reason == row.reason;
  out.pass = react >= 0 && safe >= 0 && !rose && right;
  if (!right)
    note(out,
         std::string("stopped in ") +
             (entry->state == cahsor::supervisor_state_t::STATE_FAULT ? "FAULT"
                                                                      : "CONTROLLED_STOP") +
             " with " + reason_name(out.reason) + " (\"" + entry->text + "\"), expected " +
             (row.state == cahsor::supervisor_state_t::STATE_FAULT ? "FAULT" : "CONTROLLED_STOP") +
             " with " + reason_name(row.reason));
}

void degrade_reaction(const Recording& r, const Row& row, std::int64_t det, Result& out) {
  for (const auto& s : r.sups) {
    if (s.t >= det && s.state == row.state) {
      out.reason = s.reason;
      out.reason_text = s.text;
      break;
    }
  }
  std::int64_t react = -1, safe = -1;
  bool over = false;
  for (const auto& k : r.ticks) {
    if (k.t < det || k.t > r.end) continue;
    if (react < 0 && k.state == row.state && k.cap <= row.cap_mps + 1e-6) react = k.t;
    if (react < 0) continue;
    const double c = k.sent ? std::abs(k.out) : 0.0;
    if (safe < 0 && c <= row.cap_mps + 1e-3) safe = k.t;
    if (safe >= 0 && c > row.cap_mps + 1e-3) over = true;
  }
  if (react >= 0) out.react_ms = ms(r.inject, react);
  if (safe >= 0) out.safe_ms = ms(r.inject, safe);
  if (react < 0) note(out, "the cap never came into force in DEGRADED");
  if (over) note(out, "the command exceeded the cap after reaching it");
  out.pass = react >= 0 && safe >= 0 && !over && out.reason == row.reason;
  if (react >= 0 && out.reason != row.reason)
    note(out, std::string("degraded with ") + reason_name(out.reason));
}

// Nothing but the flag (warn) or nothing at all (ignore): the state stays ACTIVE and the cap
// stays what it was from the injection until the fault's consequences have settled.
bool unchanged(const Recording& r, std::int64_t from, std::int64_t to, Result& out) {
  double cap = -1;
  for (const auto& k : r.ticks) {
    if (k.t < from) {
      cap = k.cap;
      continue;
    }
    if (k.t > to) break;
    if (k.state != cahsor::supervisor_state_t::STATE_ACTIVE) {
      note(out, "state changed to " + std::to_string(k.state));
      return false;
    }
    if (std::abs(k.cap - cap) > 1e-6) {
      note(out, "speed cap changed");
      return false;
    }
  }
  return true;
}

// A stall through the daemon's test hook: the injection is the time the hook logged (daemon.txt
// beside the recording, CLOCK_MONOTONIC like every t_ns); it lasts to the end of the run.
void hook_injection(const Row& row, const std::string& log_path, Recording& r) {
  const std::string daemon_log = log_path.substr(0, log_path.find_last_of('/') + 1) + "daemon.txt";
  std::ifstream f(daemon_log);
  const std::string mark = "thread '" + row.stall_thread + "' stalls now (CAHSOR_TEST_STALL) t_ns=";
  for (std::string line; std::getline(f, line);) {
    const auto at = line.find(mark);
    if (at == std::string::npos) continue;
    r.inject = std::stoll(line.substr(at + mark.size()));
    r.end = r.ticks.empty() ? r.inject : r.ticks.back().t;
    return;
  }
}

}  // namespace

Result analyze(const Row& row, const std::string& log_path) {
  Result out;
  out.row = row.name;
  if (row.reaction == Reaction::kNotApplicable) {
    out.verdict = "N/A";
    out.notes = row.why;
    return out;
  }
  const std::string dir = log_path.substr(0, log_path.find_last_of('/') + 1);
  if (std::ifstream skipped(dir + "not_run"); skipped) {
    out.verdict = "N/A";
    std::getline(skipped, out.notes);
    return out;
  }
  Recording r;
  const bool have = read(log_path, r);
  if (have && !row.stall_thread.empty()) hook_injection(row, log_path, r);
  if (!have || r.inject < 0) {
    out.verdict = "FAIL";
    out.notes = log_path + ": no recording with an injection event";
    return out;
  }
  out.recorded = true;
  out.inject_s = static_cast<double>(r.inject) / 1e9;
  completeness(r, row, out);
  if (!out.complete)
    note(out, out.loss_after_publish
                  ? "recording incomplete: messages the daemon published (no ring drop, no publish "
                    "failure) are missing from the log"
                  : "recording incomplete");
  for (const auto& k : r.ticks) {
    if (k.t <= r.inject)
      out.engaged_at_injection = k.state == cahsor::supervisor_state_t::STATE_ACTIVE;
  }
  if (!out.engaged_at_injection) note(out, "not ACTIVE at the injection: the run measured nothing");
  std::int64_t flags_before = 0;
  for (const auto& s : r.sups) {
    if (s.t <= r.inject) flags_before = s.flags;
  }
  const std::int64_t settle = r.end + kSettleNs;
  std::int64_t det = -1, first_new = -1, new_flags = 0;
  for (const auto& s : r.sups) {
    if (s.t < r.inject || s.t > settle) continue;
    const std::int64_t fresh = s.flags & ~flags_before;
    if (fresh != 0 && first_new < 0) first_new = s.t;
    new_flags |= fresh;
    bool mine = has_flag(s.flags, row.reason);
    if (row.reaction == Reaction::kStopOrIgnore) {
      for (auto c : row.also)
        mine = mine || has_flag(fresh, c);
    }
    if (det < 0 && mine) det = s.t;
  }
  if (det >= 0) out.detect_ms = ms(r.inject, det);

  switch (row.reaction) {
    case Reaction::kStop:
    case Reaction::kDegrade:
      if (det < 0) {
        note(out, std::string("never detected as ") + reason_name(row.reason) +
                      " (new flags: " + flag_names(new_flags) + ")");
        break;
      }
      if (row.reaction == Reaction::kStop)
        stop_reaction(r, row, det, out);
      else
        degrade_reaction(r, row, det, out);
      break;
    case Reaction::kWarn:
      if (det < 0) {
        note(out, std::string("never flagged ") + reason_name(row.reason));
        break;
      }
      out.reason = row.reason;
      out.reason_text = "(flag only)";
      out.react_ms = out.safe_ms = out.detect_ms;
      out.pass = unchanged(r, r.inject, settle, out);
      break;
    case Reaction::kIgnore:
    case Reaction::kIgnoreCount:
      out.pass = new_flags == 0 && unchanged(r, r.inject, settle, out);
      if (new_flags != 0) note(out, "raised " + flag_names(new_flags));
      if (row.reaction == Reaction::kIgnoreCount) count_rise(r, settle, out);
      break;
    case Reaction::kStopOrIgnore:
      if (det < 0) {
        out.pass = new_flags == 0 && unchanged(r, r.inject, settle, out);
        if (new_flags != 0) note(out, "raised " + flag_names(new_flags));
        if (out.pass) note(out, "ignored");
      } else {
        // Any stop will do, on any of the vehicle-side reasons: judge it as the stop it was.
        Row as_stop = row;
        as_stop.state = -1;
        for (const auto& s : r.sups) {
          if (s.t >= det && (s.state == cahsor::supervisor_state_t::STATE_FAULT ||
                             s.state == cahsor::supervisor_state_t::STATE_CONTROLLED_STOP)) {
            as_stop.state = s.state;
            as_stop.reason = s.reason;
            break;
          }
        }
        note(out, "stopped on " + flag_names(new_flags));
        stop_reaction(r, as_stop, det, out);
      }
      break;
    case Reaction::kNotApplicable:
      break;
  }
  // Back to driving (or ready to) once the fault is gone: reported, not judged.
  for (const auto& k : r.ticks) {
    if (k.t > r.end && (k.state == cahsor::supervisor_state_t::STATE_ACTIVE ||
                        k.state == cahsor::supervisor_state_t::STATE_READY)) {
      out.recovered = true;
      break;
    }
  }
  const bool reacts = row.reaction == Reaction::kStop || row.reaction == Reaction::kDegrade ||
                      (row.reaction == Reaction::kStopOrIgnore && det >= 0);
  out.on_time =
      !reacts || (out.detect_ms && out.react_ms && *out.react_ms - *out.detect_ms <= kTargetMs);
  out.pass = out.pass && out.complete && out.engaged_at_injection;
  out.verdict = out.pass && out.on_time ? "PASS" : "FAIL";
  if (out.pass && !out.on_time) note(out, "reaction later than 100 ms after detection");
  return out;
}

const char* reason_name(std::int16_t code) {
  return cahsor::daemon::to_string(static_cast<cahsor::daemon::ReasonCode>(code));
}

}  // namespace cahsor::fault_matrix
