#pragma once
// Single-writer single-reader latest-value cell for payloads too large or not trivially copyable
// for a Mailbox (camera frames, patch grids): three slots allocated before the threads start, an
// index exchange to publish or take. The writer fills back() in place and publish()es it; the
// reader take()s the newest published slot and reads front() until its next take(). Neither side
// ever waits for or copies from the other; an unread value is replaced by a newer one (counted).

#include <array>
#include <atomic>
#include <cstdint>

namespace cahsor::daemon {

template <typename T>
class TripleBuffer {
 public:
  TripleBuffer() = default;
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  // Start-up only (before the threads run): shape every slot (preallocate its storage).
  template <typename F>
  void init(F&& f) {
    for (T& s : slots_)
      f(s);
  }

  // ---- writer thread ----
  T& back() noexcept { return slots_[back_]; }
  void publish() noexcept {
    const std::uint32_t prev =
        middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);  // hands back_ over
    if (prev & kFresh) {
      overwritten_.store(overwritten_.load(std::memory_order_relaxed) + 1,
                         std::memory_order_relaxed);
    }
    back_ = prev & kIndex;
    published_.store(published_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }

  // ---- reader thread ----
  // True when a value newer than the current front() was taken.
  bool take() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  const T& front() const noexcept { return slots_[front_]; }

  // ---- any thread ----
  std::uint64_t published() const noexcept { return published_.load(std::memory_order_acquire); }
  // Values published but replaced before the reader took them.
  std::uint64_t overwritten() const noexcept {
    return overwritten_.load(std::memory_order_relaxed);
  }

 private:
  static constexpr std::uint32_t kIndex = 3U;
  static constexpr std::uint32_t kFresh = 4U;
  std::array<T, 3> slots_{};
  std::uint32_t back_ = 0;                            // writer's slot
  alignas(64) std::atomic<std::uint32_t> middle_{1};  // the hand-over slot (+ fresh bit)
  std::uint32_t front_ = 2;                           // reader's slot
  alignas(64) std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> overwritten_{0};
};

}  // namespace cahsor::daemon
