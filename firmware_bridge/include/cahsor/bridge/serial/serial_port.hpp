#pragma once
// One serial-port layer for every serial sensor (IMU, GPS). Plain termios + poll, no exceptions:
// libserial throws from Close() and from its destructor once the device has vanished, which would
// reach std::terminate on an unplug (seen with Debian's libserial 1.0.0). Nothing here throws.
//
// SerialPort is one open file descriptor. SerialLink wraps it with the policy-free recovery every
// sensor needs: hang-up detection (POLLHUP/POLLERR, read() == 0, EIO), a "lost" state, and reopen
// with exponential back-off driven by an injected Clock. While the device is absent poll() blocks
// (through an injected Sleeper) until the next attempt or its timeout, whichever comes first, so a
// caller's loop runs a few times per back-off period, never spins. After construction the link
// does not allocate: error texts are formatted into a buffer reserved up front.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge::serial {

struct SerialConfig {
  std::string path;       // /dev/ttyUSB0, /dev/ttyACM0, or a pty symlink
  int baud = 115200;      // one of the standard rates 1200..4000000; ptys ignore it
  bool exclusive = true;  // TIOCEXCL: a second open by another process fails
  Duration reopen_min = std::chrono::milliseconds{100};  // first back-off after a loss
  Duration reopen_max = std::chrono::seconds{2};         // back-off doubles up to this
};

// Counters are plain integers owned by the thread that reads the port; copy them out to report.
struct SerialCounters {
  std::uint64_t bytes_rx = 0;
  std::uint64_t bytes_tx = 0;
  std::uint64_t chunks_rx = 0;      // successful read() calls
  std::uint64_t packets = 0;        // counted by the protocol driver via note_packet()
  std::uint64_t packet_errors = 0;  // checksum/length/resync events, via note_packet_error()
  std::uint64_t read_errors = 0;    // read()/poll() failures other than hang-up
  std::uint64_t write_errors = 0;
  std::uint64_t hangups = 0;  // transitions to Lost
  std::uint64_t open_attempts = 0;
  std::uint64_t open_failures = 0;
  std::uint64_t opens = 0;  // successful opens (first open + reopens)
};

// strerror() is not thread-safe and every sensor has its own thread: this uses strerror_r.
std::string errno_text(int err);

// How SerialLink waits while its device is absent. The default sleeps on CLOCK_MONOTONIC; a test
// injects one that advances its ManualClock, so back-off schedules are checked exactly.
class Sleeper {
 public:
  virtual ~Sleeper() = default;
  virtual void sleep_for(Duration d) = 0;
};

class SteadySleeper final : public Sleeper {
 public:
  void sleep_for(Duration d) override;
  static SteadySleeper& instance();
};

// Maps an integer baud rate to the termios speed constant; returns false for a non-standard rate.
bool baud_to_speed(int baud, unsigned int& speed);

enum class ReadStatus {
  kData,     // n > 0 bytes were read; rx_time is the reception timestamp of the chunk
  kTimeout,  // nothing arrived within the timeout
  kHangUp,   // the device vanished (POLLHUP/POLLERR, read()==0, EIO/ENXIO/ENODEV)
  kError,    // another error (errno in last_errno())
  kNotOpen,
};

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();  // closes the fd; never throws
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;

  // open(O_RDWR|O_NOCTTY|O_NONBLOCK), cfmakeraw, 8N1, no flow control, VMIN=0/VTIME=0, the
  // configured baud, TIOCEXCL if asked. On failure returns false and fills error (path + errno);
  // the text is assigned from a stack buffer, so an error string with capacity reserved (256)
  // does not allocate.
  bool open(const SerialConfig& config, std::string* error = nullptr);
  void close() noexcept;
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }

  // poll() for up to timeout_ms (0 = do not wait), then read what is there into buf.
  ReadStatus read(std::span<std::uint8_t> buf, int timeout_ms, std::size_t& n, MonoTime& rx_time,
                  const Clock& clock = SteadyClock::instance());
  // Writes all bytes (short poll for POLLOUT between partial writes); false on error/hang-up.
  bool write(std::span<const std::uint8_t> bytes, int timeout_ms = 100);
  int last_errno() const { return last_errno_; }

 private:
  int fd_ = -1;
  int last_errno_ = 0;
};

enum class LinkState {
  kClosed,  // never opened yet
  kOpen,    // bytes may flow
  kLost,    // the device vanished or could not be (re)opened; retrying with back-off
};

const char* to_string(LinkState s);

// A SerialPort plus recovery. Call poll() in the sensor's own thread; it never blocks longer than
// the timeout, never throws, and reopens the device on its own after a loss.
class SerialLink {
 public:
  explicit SerialLink(SerialConfig config, const Clock& clock = SteadyClock::instance(),
                      Sleeper& sleeper = SteadySleeper::instance());

  struct Chunk {
    std::span<const std::uint8_t> bytes;  // valid until the next poll()
    MonoTime rx_time;                     // taken right after read() returned
    std::uint64_t stream_offset;          // bytes received on this link before this chunk
  };

  // One step: if open, wait up to timeout_ms for data. If lost/closed: try to open when the
  // back-off has elapsed; if it is still not open, sleep until the next attempt but at most
  // timeout_ms. Returns the state after the step and fills chunk when bytes arrived (chunk.bytes
  // empty otherwise).
  LinkState poll(int timeout_ms, Chunk& chunk);

  bool write(std::span<const std::uint8_t> bytes);  // false when not open or on error
  LinkState state() const { return state_; }
  const SerialCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }
  const SerialConfig& config() const { return config_; }
  // The time of the last state change (open, lost) and of the next reopen attempt.
  MonoTime state_since() const { return state_since_; }
  MonoTime next_attempt() const { return next_attempt_; }
  // Protocol drivers count their packets and errors here so one place reports a port's health.
  void note_packet(std::uint64_t n = 1) { counters_.packets += n; }
  void note_packet_error(std::uint64_t n = 1) { counters_.packet_errors += n; }
  // Set true after a successful (re)open until the driver has re-sent its configuration.
  bool take_reopened() {
    bool r = reopened_;
    reopened_ = false;
    return r;
  }

 private:
  void try_open();
  // printf-style text into last_error_ (capacity reserved: no allocation).
  void set_error(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  void mark_lost();

  SerialConfig config_;
  const Clock* clock_;
  Sleeper* sleeper_;
  SerialPort port_;
  LinkState state_ = LinkState::kClosed;
  SerialCounters counters_;
  std::string last_error_;
  MonoTime state_since_{};
  MonoTime next_attempt_{};
  Duration backoff_{};
  bool reopened_ = false;
  std::uint8_t buf_[4096];
};

}  // namespace cahsor::bridge::serial
