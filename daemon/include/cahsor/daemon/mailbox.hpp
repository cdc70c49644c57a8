#pragma once
// Single-writer latest-value cell (daemon/README.md "mailbox"): a seqlock. The writer never waits;
// a reader retries only while a write is in flight (a few hundred ns). The payload is stored as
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

  // Any thread. Returns the version of the value copied into `out` (0 = never written; `out` is
  // left untouched then). Versions increase by one per write, so a reader sees new data by
  // comparing with the version it last read.
  std::uint64_t read(T& out) const noexcept {
    std::uint64_t buf[kWords];
    for (;;) {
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
  }

  std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  alignas(64) std::atomic<std::uint64_t> seq_{0};
  std::atomic<std::uint64_t> words_[kWords] = {};
};

}  // namespace cahsor::daemon
