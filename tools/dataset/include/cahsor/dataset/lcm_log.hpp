#pragma once
// Reading lcm-logger event logs (the LCM log file format: per event a 28-byte big-endian header,
// sync word 0xEDA1DA01, event number i64, timestamp i64 in microseconds, channel length i32, data
// length i32, then the channel name and the data) without trusting them: every fault is reported
// with the file and the byte offset where it starts, and reading goes on at the next event that
// is whole, so a damaged record costs that record and nothing else. A log that ends inside an
// event (a logger killed mid-write) reports the truncation and keeps every event before it.
//
// LogParser works on bytes in memory (pure: the fuzz harness drives it); LogFile maps a file.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cahsor::dataset {

inline constexpr std::uint32_t kLcmSyncWord = 0xEDA1DA01u;
inline constexpr std::size_t kLcmEventHeader = 28;
// Longest channel name accepted (LCM itself allows 63 characters) and largest payload.
inline constexpr std::int32_t kMaxChannelLength = 255;
inline constexpr std::int64_t kMaxEventData = std::int64_t{1} << 28;  // 256 MiB

struct LogEvent {
  std::uint64_t offset = 0;   // byte offset of the event's sync word in the log
  std::int64_t eventnum = 0;  // as the logger numbered it
  std::int64_t utime_us = 0;  // the logger's wall clock at reception
  std::string_view channel;   // views into the log's bytes: valid while the log is
  std::span<const std::uint8_t> data;
  std::uint64_t data_offset() const { return offset + kLcmEventHeader + channel.size(); }
};

struct LogError {
  std::string file;
  std::uint64_t offset = 0;  // where the damage starts
  std::string what;
  std::string describe() const;  // "FILE: byte OFFSET: WHAT"
};

class LogParser {
 public:
  // `name` is used in errors (the file's path).
  LogParser(std::span<const std::uint8_t> bytes, std::string name);
  // The next whole event, false at the end. Damage on the way is appended to errors().
  bool next(LogEvent& out);
  // The event whose sync word is at `offset` (one returned by next() before), without moving.
  bool event_at(std::uint64_t offset, LogEvent& out) const;
  const std::vector<LogError>& errors() const { return errors_; }
  void add_error(std::uint64_t offset, std::string what);
  std::uint64_t position() const { return pos_; }
  std::uint64_t size() const { return bytes_.size(); }
  std::span<const std::uint8_t> bytes() const { return bytes_; }
  const std::string& name() const { return name_; }

 private:
  enum class Header { kOk, kBad, kShort };
  // Checks the header at `at`; on kOk fills the lengths. `why` says what is wrong.
  Header check(std::uint64_t at, std::int32_t& chan, std::int64_t& data, std::string& why) const;
  std::uint64_t resync(std::uint64_t from) const;  // next offset with a whole event, or size

  std::span<const std::uint8_t> bytes_;
  std::string name_;
  std::uint64_t pos_ = 0;
  std::vector<LogError> errors_;
};

// A log file mapped read-only. Throws std::runtime_error naming the file when it cannot be read.
class LogFile {
 public:
  explicit LogFile(const std::string& path);
  ~LogFile();
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;
  LogParser& parser() { return *parser_; }
  const LogParser& parser() const { return *parser_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  const std::uint8_t* map_ = nullptr;
  std::size_t size_ = 0;
  std::unique_ptr<LogParser> parser_;
};

}  // namespace cahsor::dataset
