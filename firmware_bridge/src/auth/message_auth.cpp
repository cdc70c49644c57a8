#include "cahsor/bridge/auth/message_auth.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace cahsor::bridge::auth {

namespace {

constexpr char kDomain[] = "cahsor-auth-v1";

void init_sodium() {
  if (sodium_init() < 0) throw AuthError("libsodium failed to initialise");
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw AuthError("auth key file '" + path + "': " + what);
}

}  // namespace

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kOk:
      return "ok";
    case Verdict::kMalformed:
      return "malformed";
    case Verdict::kBadMac:
      return "bad MAC";
    case Verdict::kWrongEpoch:
      return "wrong epoch (made for another run of the daemon)";
    case Verdict::kReplayed:
      return "replayed (counter not rising)";
    case Verdict::kRetiredSession:
      return "retired session";
  }
  return "?";
}

Key load_key(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) fail(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    fail(path, std::string("fstat: ") + std::strerror(err));
  }
  char buf[130];
  const ssize_t n = S_ISREG(st.st_mode) ? ::read(fd, buf, sizeof buf) : -1;
  ::close(fd);
  if (!S_ISREG(st.st_mode)) fail(path, "not a regular file");
  if (st.st_uid != 0 && st.st_uid != ::geteuid())
    fail(path, "owned by uid " + std::to_string(st.st_uid) + " (must be root or this user)");
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    fail(path, std::string("mode ") + mode + ": group or others may access it (chmod 600)");
  }
  std::size_t len = n > 0 ? static_cast<std::size_t>(n) : 0;
  while (len > 0 && (buf[len - 1] == '\n' || buf[len - 1] == '\r'))
    --len;
  if (len != 2 * kKeyBytes)
    fail(path, "holds " + std::to_string(len) + " characters, expected " +
                   std::to_string(2 * kKeyBytes) + " hexadecimal digits");
  Key k;
  for (std::size_t i = 0; i < kKeyBytes; ++i) {
    const int hi = hex_value(buf[2 * i]), lo = hex_value(buf[2 * i + 1]);
    if (hi < 0 || lo < 0)
      fail(path, "byte offset " + std::to_string(hi < 0 ? 2 * i : 2 * i + 1) +
                     ": not a hexadecimal digit");
    k.bytes[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  return k;
}

void write_key(const std::string& path) {
  init_sodium();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) fail(path, std::string("cannot create: ") + std::strerror(errno));
  std::array<std::uint8_t, kKeyBytes> raw{};
  randombytes_buf(raw.data(), raw.size());
  char hex[2 * kKeyBytes + 2];
  sodium_bin2hex(hex, sizeof hex, raw.data(), raw.size());
  sodium_memzero(raw.data(), raw.size());
  const std::size_t len = 2 * kKeyBytes;
  hex[len] = '\n';
  const bool ok = ::write(fd, hex, len + 1) == static_cast<ssize_t>(len + 1);
  sodium_memzero(hex, sizeof hex);
  ::close(fd);
  if (!ok) fail(path, "short write");
}

std::int64_t random_id() {
  init_sodium();
  std::uint64_t v = 0;
  while (v == 0) {
    randombytes_buf(&v, sizeof v);
    v &= 0x7fffffffffffffffULL;
  }
  return static_cast<std::int64_t>(v);
}

std::array<std::uint8_t, kMacBytes> compute_mac(const Key& key, std::string_view channel,
                                                std::span<const std::uint8_t> signed_bytes) {
  crypto_auth_hmacsha256_state st;
  crypto_auth_hmacsha256_init(&st, key.bytes.data(), key.bytes.size());
  const unsigned char nul = 0;
  crypto_auth_hmacsha256_update(&st, reinterpret_cast<const unsigned char*>(kDomain),
                                sizeof kDomain - 1);
  crypto_auth_hmacsha256_update(&st, &nul, 1);
  crypto_auth_hmacsha256_update(&st, reinterpret_cast<const unsigned char*>(channel.data()),
                                channel.size());
  crypto_auth_hmacsha256_update(&st, &nul, 1);
  crypto_auth_hmacsha256_update(&st, signed_bytes.data(), signed_bytes.size());
  std::array<std::uint8_t, kMacBytes> out{};
  crypto_auth_hmacsha256_final(&st, out.data());
  return out;
}

Verifier::Verifier(const Key& key, std::string channel, std::int64_t epoch)
    : key_(key), channel_(std::move(channel)), epoch_(epoch) {
  init_sodium();
}

Verdict Verifier::judge(std::span<const std::uint8_t> payload, std::int64_t epoch,
                        std::int64_t session, std::int64_t counter) const {
  if (payload.size() < kMacBytes) return Verdict::kMalformed;
  const std::size_t n = payload.size() - kMacBytes;
  const auto mac = compute_mac(key_, channel_, payload.first(n));
  if (crypto_verify_32(mac.data(), payload.data() + n) != 0) return Verdict::kBadMac;
  if (epoch != epoch_) return Verdict::kWrongEpoch;
  if (session == session_) return counter > counter_ ? Verdict::kOk : Verdict::kReplayed;
  if (std::find(retired_.begin(), retired_.end(), session) != retired_.end())
    return Verdict::kRetiredSession;
  return Verdict::kOk;
}

Verdict Verifier::verify(std::span<const std::uint8_t> payload, std::int64_t epoch,
                         std::int64_t session, std::int64_t counter) {
  const Verdict v = session == 0 ? Verdict::kMalformed : judge(payload, epoch, session, counter);
  switch (v) {
    case Verdict::kOk:
      ++counters_.accepted;
      if (session != session_) {
        if (session_ != 0) {
          retired_[retired_next_] = session_;
          retired_next_ = (retired_next_ + 1) % kRetired;
        }
        session_ = session;
      }
      counter_ = counter;
      break;
    case Verdict::kMalformed:
      ++counters_.malformed;
      break;
    case Verdict::kBadMac:
      ++counters_.bad_mac;
      break;
    case Verdict::kWrongEpoch:
      ++counters_.wrong_epoch;
      break;
    case Verdict::kReplayed:
      ++counters_.replayed;
      break;
    case Verdict::kRetiredSession:
      ++counters_.retired_session;
      break;
  }
  return v;
}

Signer::Signer(const Key& key, std::string channel)
    : key_(key), channel_(std::move(channel)), session_(random_id()) {}

void Signer::sign(std::span<std::uint8_t> encoded) const {
  if (encoded.size() < kMacBytes) throw AuthError("message too short to carry a MAC");
  const std::size_t n = encoded.size() - kMacBytes;
  const auto mac = compute_mac(key_, channel_, encoded.first(n));
  std::copy(mac.begin(), mac.end(), encoded.begin() + static_cast<std::ptrdiff_t>(n));
}

}  // namespace cahsor::bridge::auth
