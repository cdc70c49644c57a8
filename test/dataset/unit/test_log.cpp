// The lcm-logger log reader: every event of a whole log; damage named by byte offset, the events
// around it kept.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "cahsor/dataset/lcm_log.hpp"

using namespace cahsor::dataset;

namespace {

void put_be(std::vector<std::uint8_t>& b, std::uint64_t v, int n) {
  for (int i = n - 1; i >= 0; --i)
    b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

// Appends one event; returns its offset.
std::uint64_t event(std::vector<std::uint8_t>& b, const std::string& channel,
                    const std::vector<std::uint8_t>& data, std::int64_t num) {
  const std::uint64_t at = b.size();
  put_be(b, kLcmSyncWord, 4);
  put_be(b, static_cast<std::uint64_t>(num), 8);
  put_be(b, static_cast<std::uint64_t>(1000 + num), 8);
  put_be(b, channel.size(), 4);
  put_be(b, data.size(), 4);
  b.insert(b.end(), channel.begin(), channel.end());
  b.insert(b.end(), data.begin(), data.end());
  return at;
}

std::vector<std::uint8_t> payload(int n, std::uint8_t fill) {
  return std::vector<std::uint8_t>(static_cast<std::size_t>(n), fill);
}

std::vector<LogEvent> all(LogParser& p) {
  std::vector<LogEvent> out;
  LogEvent ev;
  while (p.next(ev))
    out.push_back(ev);
  return out;
}

}  // namespace

TEST_CASE("log reader: a whole log gives every event and no error") {
  std::vector<std::uint8_t> b;
  std::vector<std::uint64_t> at;
  for (int i = 0; i < 5; ++i)
    at.push_back(
        event(b, "CH_" + std::to_string(i), payload(10 * i, static_cast<std::uint8_t>(i)), i));
  LogParser p(b, "x.lcmlog");
  const auto ev = all(p);
  REQUIRE(ev.size() == 5);
  CHECK(p.errors().empty());
  for (int i = 0; i < 5; ++i) {
    CHECK(ev[static_cast<std::size_t>(i)].offset == at[static_cast<std::size_t>(i)]);
    CHECK(ev[static_cast<std::size_t>(i)].channel == "CH_" + std::to_string(i));
    CHECK(ev[static_cast<std::size_t>(i)].data.size() == static_cast<std::size_t>(10 * i));
    CHECK(ev[static_cast<std::size_t>(i)].eventnum == i);
    CHECK(ev[static_cast<std::size_t>(i)].utime_us == 1000 + i);
  }
  LogEvent again;
  REQUIRE(p.event_at(at[3], again));
  CHECK(again.channel == "CH_3");
  CHECK_FALSE(p.event_at(at[3] + 1, again));
}

TEST_CASE("log reader: a damaged event is named by offset, the events after it are read") {
  std::vector<std::uint8_t> b;
  std::vector<std::uint64_t> at;
  for (int i = 0; i < 6; ++i)
    at.push_back(event(b, "CHAN", payload(33, 0x11), i));
  SECTION("bad sync word") {
    b[at[2]] ^= 0xFF;
    LogParser p(b, "bad.lcmlog");
    const auto ev = all(p);
    REQUIRE(ev.size() == 5);
    CHECK(ev[2].offset == at[3]);
    REQUIRE(p.errors().size() == 1);
    CHECK(p.errors()[0].offset == at[2]);
    CHECK(p.errors()[0].describe().find("bad.lcmlog: byte " + std::to_string(at[2]) + ": ") == 0);
    CHECK(p.errors()[0].what.find("sync word") != std::string::npos);
    CHECK(p.errors()[0].what.find("next event at byte " + std::to_string(at[3])) !=
          std::string::npos);
  }
  SECTION("a length that runs past the end, another further on") {
    b[at[1] + 24] = 0x7F;  // data length ~2 GB
    b[at[4] + 21] = 0x01;  // channel length 65540
    LogParser p(b, "len.lcmlog");
    const auto ev = all(p);
    REQUIRE(ev.size() == 4);
    REQUIRE(p.errors().size() == 2);
    CHECK(p.errors()[0].offset == at[1]);
    CHECK(p.errors()[1].offset == at[4]);
    CHECK(p.errors()[1].what.find("channel length") != std::string::npos);
  }
  SECTION("garbage between two events") {
    std::vector<std::uint8_t> g(b.begin(), b.begin() + static_cast<long>(at[3]));
    const std::uint64_t junk = g.size();
    for (int i = 0; i < 100; ++i)
      g.push_back(static_cast<std::uint8_t>(i == 50 ? 0xED : i));
    g.insert(g.end(), b.begin() + static_cast<long>(at[3]), b.end());
    LogParser p(g, "junk.lcmlog");
    CHECK(all(p).size() == 6);
    REQUIRE(p.errors().size() == 1);
    CHECK(p.errors()[0].offset == junk);
    CHECK(p.errors()[0].what.find("100 bytes skipped") != std::string::npos);
  }
  SECTION("a channel name that is not printable") {
    b[at[5] + kLcmEventHeader + 1] = 0x01;
    LogParser p(b, "name.lcmlog");
    CHECK(all(p).size() == 5);
    REQUIRE(p.errors().size() == 1);
    CHECK(p.errors()[0].offset == at[5]);
    CHECK(p.errors()[0].what.find("end of the file") != std::string::npos);
  }
}

TEST_CASE("log reader: a log cut inside an event keeps every event before the cut") {
  std::vector<std::uint8_t> b;
  std::vector<std::uint64_t> at;
  for (int i = 0; i < 4; ++i)
    at.push_back(event(b, "CHAN", payload(40, 0x22), i));
  for (const std::uint64_t cut : {at[3] + 5, at[3] + 30, b.size() - 1}) {
    std::vector<std::uint8_t> t(b.begin(), b.begin() + static_cast<long>(cut));
    LogParser p(t, "cut.lcmlog");
    CHECK(all(p).size() == 3);
    REQUIRE(p.errors().size() == 1);
    CHECK(p.errors()[0].offset == at[3]);
    CHECK(p.errors()[0].what.find("truncated") != std::string::npos);
  }
  LogParser empty(std::span<const std::uint8_t>{}, "empty.lcmlog");
  CHECK(all(empty).empty());
  CHECK(empty.errors().empty());
}

TEST_CASE("log file: an unreadable path throws naming it") {
  CHECK_THROWS_WITH(LogFile("/nonexistent/x.lcmlog"), Catch::Contains("/nonexistent/x.lcmlog"));
}
