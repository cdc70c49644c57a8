#include "cahsor/daemon/health.hpp"

#include <algorithm>

namespace cahsor::daemon {

ThreadSlot* HealthRegistry::add(std::string_view name, bool critical, bool started) {
  if (size_ == kMaxThreads) return nullptr;
  ThreadSlot& s = slots_[size_++];
  const std::size_t n = std::min(name.size(), s.name.size() - 1);
  std::copy_n(name.data(), n, s.name.data());  // a slot is used once: name{} stays terminated
  s.critical = critical && started;
  s.started = started;
  return &s;
}

std::uint32_t HealthRegistry::stalled(MonoTime now, Duration timeout, MonoTime since) const {
  std::uint32_t mask = 0;
  for (std::size_t i = 0; i != size_; ++i) {
    const ThreadSlot& s = slots_[i];
    if (!s.critical) continue;
    const std::int64_t last = s.last_progress_ns.load(std::memory_order_acquire);
    const MonoTime t = last == 0 ? since : from_ns(last);
    if (now - t > timeout) mask |= 1U << i;
  }
  return mask;
}

bool ProgressGate::check() {
  bool all = true;
  std::uint32_t stuck = 0;
  for (std::size_t i = 0; i != reg_.size(); ++i) {
    const std::uint64_t l = reg_[i].loops.load(std::memory_order_relaxed);
    if (reg_[i].critical && (!primed_ || l == last_[i])) {
      all = false;
      if (primed_) stuck |= 1U << i;
    }
    last_[i] = l;
  }
  stuck_ = stuck;
  const bool was_primed = primed_;
  primed_ = true;
  return was_primed && all;
}

}  // namespace cahsor::daemon
