// Queue throughput and round trip: cahsord's SpscRing against moodycamel::ReaderWriterQueue
// (Debian libreaderwriterqueue-dev, the library the issue names), side by side in one run, two
// threads, same item types, same machine. Each figure is the median of 5 runs. A side that finds
// the queue full/empty yields (both queues alike), so the figures stay meaningful on a machine
// with fewer free cores than threads.
//   bench_queues [items_per_run]
#include <readerwriterqueue/readerwriterqueue.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "bench_util.hpp"
#include "cahsor/daemon/spsc_ring.hpp"

using cahsor::daemon::SpscRing;
using Clock = std::chrono::steady_clock;

namespace {

struct Big {  // about the size of a CAN frame record with a timestamp
  std::uint64_t seq;
  std::uint64_t payload[7];
};

constexpr std::size_t kCap = 1024;

template <typename T>
struct Ours {
  SpscRing<T, kCap> q;
  bool push(const T& v) { return q.try_push(v); }
  bool pop(T& v) { return q.try_pop(v); }
  static const char* name() { return "cahsor SpscRing"; }
};
template <typename T>
struct Moody {
  moodycamel::ReaderWriterQueue<T> q{kCap};  // preallocated; try_enqueue never allocates
  bool push(const T& v) { return q.try_enqueue(v); }
  bool pop(T& v) { return q.try_dequeue(v); }
  static const char* name() { return "moodycamel ReaderWriterQueue"; }
};

template <typename T>
T make(std::uint64_t i) {
  if constexpr (std::is_same_v<T, std::uint64_t>)
    return i;
  else {
    T t{};
    t.seq = i;
    return t;
  }
}
template <typename T>
std::uint64_t seq_of(const T& t) {
  if constexpr (std::is_same_v<T, std::uint64_t>)
    return t;
  else
    return t.seq;
}

// Items per second, producer and consumer on two threads.
template <typename Q, typename T>
double throughput(std::uint64_t n) {
  auto q = std::make_unique<Q>();
  std::atomic<bool> go{false};
  std::thread prod([&] {
    while (!go.load()) {
    }
    for (std::uint64_t i = 0; i < n;) {
      if (q->push(make<T>(i)))
        ++i;
      else
        std::this_thread::yield();
    }
  });
  const auto t0 = Clock::now();
  go = true;
  T v{};
  std::uint64_t expect = 0, bad = 0;
  while (expect < n) {
    if (q->pop(v)) {
      bad += seq_of(v) != expect;
      ++expect;
    } else {
      std::this_thread::yield();
    }
  }
  const auto t1 = Clock::now();
  prod.join();
  if (bad) std::fprintf(stderr, "order error in %s\n", Q::name());
  return static_cast<double>(n) / std::chrono::duration<double>(t1 - t0).count();
}

// Round trip through two queues (ping-pong), ns per round trip.
template <typename Q>
double round_trip(int n) {
  auto a = std::make_unique<Q>();
  auto b = std::make_unique<Q>();
  std::thread echo([&] {
    std::uint64_t v;
    for (int i = 0; i < n; ++i) {
      while (!a->pop(v))
        std::this_thread::yield();
      while (!b->push(v))
        std::this_thread::yield();
    }
  });
  const auto t0 = Clock::now();
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) {
    while (!a->push(static_cast<std::uint64_t>(i)))
      std::this_thread::yield();
    while (!b->pop(v))
      std::this_thread::yield();
  }
  const auto t1 = Clock::now();
  echo.join();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / n;
}

struct OursTag {
  template <typename T>
  using Q = Ours<T>;
};
struct MoodyTag {
  template <typename T>
  using Q = Moody<T>;
};

template <typename F>
double median_of(int runs, F f) {
  std::vector<double> v;
  for (int i = 0; i < runs; ++i)
    v.push_back(f());
  return cahsor::bench::percentiles(v).p50;
}

}  // namespace

int main(int argc, char** argv) {
  const std::uint64_t n = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 2000000;
  std::printf(
      "SPSC queues, 2 threads, capacity %zu, %llu items per run, median of 5 runs (%u CPUs)\n",
      kCap, static_cast<unsigned long long>(n), std::thread::hardware_concurrency());
  std::printf("%-30s %16s %16s %16s\n", "queue", "u64 Mitems/s", "64 B Mitems/s", "round trip ns");
  auto row = [&](auto tag) {
    using Q8 = typename decltype(tag)::template Q<std::uint64_t>;
    using Q64 = typename decltype(tag)::template Q<Big>;
    const double t8 = median_of(5, [&] { return throughput<Q8, std::uint64_t>(n); });
    const double t64 = median_of(5, [&] { return throughput<Q64, Big>(n); });
    const double rt = median_of(5, [&] { return round_trip<Q8>(20000); });
    std::printf("%-30s %16.1f %16.1f %16.0f\n", Q8::name(), t8 / 1e6, t64 / 1e6, rt);
  };
  row(OursTag{});
  row(MoodyTag{});
  row(OursTag{});  // again, to show run-to-run spread on a shared machine
  row(MoodyTag{});
  std::printf(
      "note: a cross-core cache-line transfer took ~600 ns on the 2-core development VM;\n"
      "      the daemon moves 1e2-1e3 items/s per queue, far below either figure.\n");
  return 0;
}
