// Two-thread stress of SpscRing and Mailbox. Under ThreadSanitizer (tools/test stage tsan) any
// data race fails the run; in every build the content checks below catch lost, duplicated,
// reordered or torn values.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdint>
#include <thread>

#include "cahsor/daemon/mailbox.hpp"
#include "cahsor/daemon/spsc_ring.hpp"
#include "cahsor/daemon/triple_buffer.hpp"

using cahsor::daemon::Mailbox;
using cahsor::daemon::SpscRing;
using cahsor::daemon::TripleBuffer;

namespace {
struct Item {
  std::uint64_t seq;
  std::uint64_t check;  // = ~seq
};
struct Wide {  // larger than one word: a torn read would mix two writes
  std::uint64_t a[9];
};
}  // namespace

TEST_CASE("SpscRing: two threads, every item once and in order") {
  static SpscRing<Item, 256> ring;
  constexpr std::uint64_t kCount = 200000;
  std::thread producer([] {
    for (std::uint64_t i = 0; i < kCount;) {
      if (ring.try_push(Item{i, ~i}))
        ++i;
      else
        std::this_thread::yield();
    }
  });
  std::uint64_t expect = 0;
  bool ok = true;
  while (expect < kCount) {
    Item it{};
    if (ring.try_pop(it)) {
      ok = ok && it.seq == expect && it.check == ~expect;
      ++expect;
    } else {
      std::this_thread::yield();
    }
  }
  producer.join();
  CHECK(ok);
  const auto c = ring.counters();
  CHECK(c.pushed == kCount);
  CHECK(c.high_water <= 256);
  CHECK(c.high_water >= 1);
  Item extra{};
  CHECK_FALSE(ring.try_pop(extra));
}

TEST_CASE("Mailbox: readers never see a torn or older value") {
  static Mailbox<Wide> box;
  constexpr std::uint64_t kWrites = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kWrites; ++i) {
      Wide w;
      for (auto& x : w.a)
        x = i;
      box.write(w);
    }
    done.store(true);
  });
  bool consistent = true, monotonic = true;
  std::uint64_t last_version = 0, last_value = 0, reads = 0;
  auto read_some = [&] {
    Wide w{};
    const std::uint64_t v = box.read(w);
    if (v == 0 || v == box.kContended) return;  // never written / gave up: `w` untouched
    ++reads;
    for (auto x : w.a)
      consistent = consistent && x == w.a[0];
    monotonic = monotonic && v >= last_version && w.a[0] >= last_value;
    // The version is the write count: value i was written as the i-th write.
    consistent = consistent && w.a[0] == v;
    last_version = v;
    last_value = w.a[0];
  };
  while (!done.load())
    read_some();
  read_some();
  writer.join();
  CHECK(consistent);
  CHECK(monotonic);
  CHECK(reads > 0);
  CHECK(last_version == kWrites);
}

TEST_CASE("TripleBuffer: the reader sees whole values, never older ones, and the last one") {
  // Large non-atomic payloads written in place (camera frames, patch sets): a slot shared by
  // both sides at once is a data race ThreadSanitizer reports, and a torn value fails the checks.
  static TripleBuffer<Wide> tb;
  constexpr std::uint64_t kWrites = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kWrites; ++i) {
      for (auto& x : tb.back().a)
        x = i;
      tb.publish();
    }
    done.store(true);
  });
  bool consistent = true, monotonic = true;
  std::uint64_t last = 0, takes = 0;
  auto take_some = [&] {
    if (!tb.take()) return;
    ++takes;
    const Wide& w = tb.front();
    for (auto x : w.a)
      consistent = consistent && x == w.a[0];
    monotonic = monotonic && w.a[0] > last;
    last = w.a[0];
  };
  while (!done.load())
    take_some();
  take_some();
  writer.join();
  CHECK(consistent);
  CHECK(monotonic);
  CHECK(takes > 0);
  CHECK(last == kWrites);
  CHECK(tb.published() == kWrites);
  CHECK(tb.overwritten() + takes == kWrites);  // every value was either taken or replaced
}
