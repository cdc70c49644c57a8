#pragma once
// Single-writer latest-value cell (a "topic" of daemon/README.md): a seqlock. The writer never
// waits; a reader retries only while a write is in flight, and at most kMaxRetries times: a
// SCHED_FIFO reader spinning on a preempted SCHED_OTHER writer on the same CPU would otherwise
// starve it forever. A reader that gives up keeps its last good copy. The payload is stored as
// atomic words, so a torn read is detected by the sequence check and is never a C++ data race
// (ThreadSanitizer-clean, unlike a memcpy seqlock). T must be trivially copyable.
// Ordering without stand-alone fences (which ThreadSanitizer does not model, and g++ refuses under
// -fsanitize=thread): each payload store is a release, so it cannot become visible before the odd
// sequence number; each payload load is an acquire, so the second sequence load cannot move above
// it. On x86 and ARMv8 (ldar/stlr) these cost no more than the fenced version.

#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace cahsor::daemon {

template <typename T>
class Mailbox {
  static_assert(std::is_trivially_copyable_v<T>, "mailbox payloads are copied word by word");
  static constexpr std::size_t kWords =
      (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  Mailbox() = default;
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  // Writer thread only.
  void write(const T& v) noexcept {
    std::uint64_t buf[kWords] = {};
    std::memcpy(buf, &v, sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: write in progress
    for (std::size_t i = 0; i < kWords; ++i)
      words_[i].store(buf[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  static constexpr int kMaxRetries = 64;
  static constexpr std::uint64_t kContended = ~std::uint64_t{0};

  // Any thread. Returns the version of the value copied into `out` (0 = never written; `out` is
  // left untouched then). Versions increase by one per write, so a reader sees new data by
  // comparing with the version it last read. When every one of kMaxRetries attempts met a write
  // in flight, `out` is left untouched (the caller's last good value), the event is counted
  // (contended()) and kContended is returned.
  std::uint64_t read(T& out) const noexcept {
    std::uint64_t buf[kWords];
    for (int attempt = 0; attempt < kMaxRetries; ++attempt) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 == 0) return 0;
      if (s1 & 1U) continue;
      for (std::size_t i = 0; i < kWords; ++i)
        buf[i] = words_[i].load(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s1) {
        std::memcpy(&out, buf, sizeof(T));
        return s1 / 2;
      }
    }
    contended_.fetch_add(1, std::memory_order_relaxed);
    return kContended;
  }

  std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire) / 2; }
  // Reads that gave up (every attempt met a write in flight).
  std::uint64_t contended() const noexcept { return contended_.load(std::memory_order_relaxed); }

#ifdef CAHSOR_TEST_HOOKS
  // Test builds only: leave the sequence odd, as a writer preempted mid-write does.
  void test_begin_write() noexcept {
    seq_.fetch_add(1, std::memory_order_relaxed);
  }
  void test_end_write() noexcept {
    seq_.fetch_add(1, std::memory_order_release);
  }
#endif

 private:
  alignas(64) std::atomic<std::uint64_t> seq_{0};
  std::atomic<std::uint64_t> words_[kWords] = {};
  mutable std::atomic<std::uint64_t> contended_{0};
};

}  // namespace cahsor::daemon
