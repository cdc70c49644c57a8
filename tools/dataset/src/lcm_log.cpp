#include "cahsor/dataset/lcm_log.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace cahsor::dataset {

namespace {

std::uint64_t be(std::span<const std::uint8_t> b, std::uint64_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v = (v << 8) | b[at + static_cast<std::uint64_t>(i)];
  return v;
}

std::string hex32(std::uint32_t v) {
  char s[16];
  std::snprintf(s, sizeof s, "0x%08X", v);
  return s;
}

}  // namespace

std::string LogError::describe() const {
  return file + ": byte " + std::to_string(offset) + ": " + what;
}

LogParser::LogParser(std::span<const std::uint8_t> bytes, std::string name)
    : bytes_(bytes), name_(std::move(name)) {}

void LogParser::add_error(std::uint64_t offset, std::string what) {
  errors_.push_back({name_, offset, std::move(what)});
}

LogParser::Header LogParser::check(std::uint64_t at, std::int32_t& chan, std::int64_t& data,
                                   std::string& why) const {
  const std::uint64_t left = bytes_.size() - at;
  if (left < kLcmEventHeader) {
    why = "truncated event header: " + std::to_string(left) + " of " +
          std::to_string(kLcmEventHeader) + " bytes (the log ends inside an event)";
    return Header::kShort;
  }
  const auto sync = static_cast<std::uint32_t>(be(bytes_, at, 4));
  if (sync != kLcmSyncWord) {
    why = "not an event: sync word " + hex32(sync) + ", expected " + hex32(kLcmSyncWord);
    return Header::kBad;
  }
  chan = static_cast<std::int32_t>(static_cast<std::uint32_t>(be(bytes_, at + 20, 4)));
  data = static_cast<std::int32_t>(static_cast<std::uint32_t>(be(bytes_, at + 24, 4)));
  if (chan <= 0 || chan > kMaxChannelLength) {
    why = "channel length " + std::to_string(chan) + " outside 1.." +
          std::to_string(kMaxChannelLength);
    return Header::kBad;
  }
  if (data < 0 || data > kMaxEventData) {
    why = "data length " + std::to_string(data) + " outside 0.." + std::to_string(kMaxEventData);
    return Header::kBad;
  }
  const std::uint64_t need =
      kLcmEventHeader + static_cast<std::uint64_t>(chan) + static_cast<std::uint64_t>(data);
  if (need > left) {
    why = "truncated event: " + std::to_string(left) + " of the " + std::to_string(need) +
          " bytes its header announces (the log ends inside an event)";
    return Header::kShort;
  }
  for (std::int32_t i = 0; i < chan; ++i) {
    const std::uint8_t c = bytes_[at + kLcmEventHeader + static_cast<std::uint64_t>(i)];
    if (c < 0x21 || c > 0x7E) {
      why = "channel name byte " + std::to_string(i) + " is " + std::to_string(c) +
            ", not printable ASCII";
      return Header::kBad;
    }
  }
  return Header::kOk;
}

std::uint64_t LogParser::resync(std::uint64_t from) const {
  const std::uint8_t* base = bytes_.data();
  const std::uint64_t n = bytes_.size();
  for (std::uint64_t o = from; o + 4 <= n;) {
    const void* hit = std::memchr(base + o, 0xED, n - o - 3);
    if (hit == nullptr) break;
    o = static_cast<std::uint64_t>(static_cast<const std::uint8_t*>(hit) - base);
    std::int32_t chan = 0;
    std::int64_t data = 0;
    std::string why;
    if (be(bytes_, o, 4) == kLcmSyncWord && check(o, chan, data, why) == Header::kOk) return o;
    ++o;
  }
  return n;
}

bool LogParser::event_at(std::uint64_t offset, LogEvent& out) const {
  if (offset >= bytes_.size()) return false;
  std::int32_t chan = 0;
  std::int64_t data = 0;
  std::string why;
  if (check(offset, chan, data, why) != Header::kOk) return false;
  out.offset = offset;
  out.eventnum = static_cast<std::int64_t>(be(bytes_, offset + 4, 8));
  out.utime_us = static_cast<std::int64_t>(be(bytes_, offset + 12, 8));
  const char* c = reinterpret_cast<const char*>(bytes_.data() + offset + kLcmEventHeader);
  out.channel = std::string_view(c, static_cast<std::size_t>(chan));
  out.data = bytes_.subspan(offset + kLcmEventHeader + static_cast<std::uint64_t>(chan),
                            static_cast<std::size_t>(data));
  return true;
}

bool LogParser::next(LogEvent& out) {
  while (pos_ < bytes_.size()) {
    std::int32_t chan = 0;
    std::int64_t data = 0;
    std::string why;
    const Header h = check(pos_, chan, data, why);
    if (h == Header::kOk) {
      event_at(pos_, out);
      pos_ += kLcmEventHeader + static_cast<std::uint64_t>(chan) + static_cast<std::uint64_t>(data);
      return true;
    }
    const std::uint64_t r = resync(pos_ + 1);
    if (h == Header::kShort && r == bytes_.size()) {
      add_error(pos_, why);  // the log really ends inside this event
      pos_ = bytes_.size();
      return false;
    }
    if (h == Header::kShort) why = "event runs past the end of the file (" + why + ")";
    add_error(pos_, why + "; " + std::to_string(r - pos_) + " bytes skipped" +
                        (r < bytes_.size() ? " to the next event at byte " + std::to_string(r)
                                           : std::string(" to the end of the file")));
    pos_ = r;
  }
  return false;
}

LogFile::LogFile(const std::string& path) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(path + ": not a regular file");
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    void* m = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m == MAP_FAILED) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error(path + ": cannot map: " + std::strerror(e));
    }
    map_ = static_cast<const std::uint8_t*>(m);
  }
  ::close(fd);
  parser_ = std::make_unique<LogParser>(std::span<const std::uint8_t>(map_, size_), path);
}

LogFile::~LogFile() {
  if (map_ != nullptr) ::munmap(const_cast<std::uint8_t*>(map_), size_);
}

}  // namespace cahsor::dataset
