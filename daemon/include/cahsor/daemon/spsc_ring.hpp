#pragma once
// Bounded single-producer single-consumer ring (daemon/README.md "ring"). Storage is inline (no
// heap), the capacity is a compile-time power of two, and push/pop are wait-free. Head and tail
// live on separate cache lines and each side caches the other side's index, re-reading the shared
// one only when its copy says full/empty (the technique of rigtorp/SPSCQueue on GitHub). A full
// ring refuses the push and counts a drop: a hot thread never waits for a slow consumer.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

namespace cahsor::daemon {

inline constexpr std::size_t kCacheLine = 64;

struct QueueCounters {
  std::size_t capacity = 0;
  std::size_t high_water = 0;
  std::uint64_t pushed = 0;
  std::uint64_t dropped = 0;
};

template <typename T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");
  static_assert(std::is_nothrow_copy_assignable_v<T>, "elements are copied in and out");

 public:
  static constexpr std::size_t kCapacity = N;

  // Producer side. Returns false (and counts a drop) when full.
  bool try_push(const T& v) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ >= N) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ >= N) {
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[tail & (N - 1)] = v;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer side. Returns false when empty.
  bool try_pop(T& out) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) return false;
    }
    out = slots_[head & (N - 1)];
    head_.store(head + 1, std::memory_order_release);
    // High-water mark, kept by the consumer from what it already knows (no extra shared read):
    // the elements it found waiting. tail_cache_ is refreshed whenever the ring looked empty, so
    // this is exact at the start of every drain and a lower bound in between.
    const std::uint64_t waiting = tail_cache_ - head;
    if (waiting > high_water_local_) {
      high_water_local_ = waiting;
      high_water_.store(waiting, std::memory_order_relaxed);
    }
    return true;
  }

  // Either side; a snapshot that may be stale by the time it is used.
  std::size_t size_approx() const noexcept {
    const std::uint64_t t = tail_.load(std::memory_order_acquire);
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    return static_cast<std::size_t>(t - h);
  }

  // Any thread (relaxed reads; high_water = the most elements the consumer found waiting).
  QueueCounters counters() const noexcept {
    return {N, static_cast<std::size_t>(high_water_.load(std::memory_order_relaxed)),
            tail_.load(std::memory_order_relaxed), dropped_.load(std::memory_order_relaxed)};
  }

 private:
  alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};  // written by the producer
  std::uint64_t head_cache_ = 0;                            // producer's copy of head_
  std::atomic<std::uint64_t> dropped_{0};
  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};  // written by the consumer
  std::uint64_t tail_cache_ = 0;                            // consumer's copy of tail_
  std::uint64_t high_water_local_ = 0;
  std::atomic<std::uint64_t> high_water_{0};  // written by the consumer
  alignas(kCacheLine) std::array<T, N> slots_{};
};

}  // namespace cahsor::daemon
