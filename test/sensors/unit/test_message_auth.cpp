// Operator message authentication (auth/message_auth.hpp) without LCM: key files, MACs, and the
// replay rules (epoch, session, counter).
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "cahsor/bridge/auth/message_auth.hpp"

using namespace cahsor::bridge::auth;
using Catch::Matchers::Contains;

namespace {

std::string temp_path(const char* name) {
  return std::string("/tmp/cahsor-auth-test-") + std::to_string(::getpid()) + "-" + name;
}

std::string write_file(const char* name, const std::string& text, mode_t mode) {
  const std::string p = temp_path(name);
  std::remove(p.c_str());
  std::ofstream(p) << text;
  ::chmod(p.c_str(), mode);
  return p;
}

std::string load_error(const std::string& path) {
  try {
    load_key(path);
  } catch (const AuthError& e) {
    return e.what();
  }
  return "";
}

// A message with the MAC in its last 32 bytes.
std::vector<std::uint8_t> signed_message(const Key& k, const std::string& channel, int payload) {
  std::vector<std::uint8_t> m(16 + kMacBytes, 0);
  m[0] = static_cast<std::uint8_t>(payload);
  const auto mac = compute_mac(k, channel, std::span<const std::uint8_t>(m.data(), 16));
  std::copy(mac.begin(), mac.end(), m.begin() + 16);
  return m;
}

}  // namespace

TEST_CASE("auth key file: a new key is written 0600 and reads back; never overwritten") {
  const std::string p = temp_path("new.key");
  std::remove(p.c_str());
  write_key(p);
  struct stat st {};
  REQUIRE(::stat(p.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  const Key a = load_key(p);
  CHECK_THROWS_WITH(write_key(p), Contains("cannot create"));
  CHECK(load_key(p).bytes == a.bytes);
  const std::string q = temp_path("other.key");
  std::remove(q.c_str());
  write_key(q);
  CHECK(load_key(q).bytes != a.bytes);
  std::remove(p.c_str());
  std::remove(q.c_str());
}

TEST_CASE("auth key file: each bad file is refused with the path and the reason") {
  const std::string hex(64, 'a');
  CHECK_THAT(load_error(temp_path("missing.key")), Contains("cannot open"));
  const std::string wide = write_file("wide.key", hex + "\n", 0644);
  CHECK_THAT(load_error(wide),
             Contains("auth key file '" + wide + "': mode 0644: group or others may access it"));
  const std::string shortk = write_file("short.key", "abcd\n", 0600);
  CHECK_THAT(load_error(shortk), Contains("holds 4 characters, expected 64 hexadecimal digits"));
  std::string bad = hex;
  bad[9] = 'g';
  const std::string badk = write_file("bad.key", bad, 0600);
  CHECK_THAT(load_error(badk), Contains("byte offset 9: not a hexadecimal digit"));
  CHECK_THAT(load_error("/tmp"), Contains("not a regular file"));
  const std::string good = write_file("good.key", std::string(62, '0') + "fF\r\n", 0400);
  const Key k = load_key(good);
  CHECK(k.bytes[31] == 0xFF);
  CHECK(k.bytes[0] == 0x00);
  for (const auto& f : {wide, shortk, badk, good})
    std::remove(f.c_str());
}

TEST_CASE("auth: MACs depend on key, channel and every byte") {
  Key a, b;
  a.bytes.fill(1);
  b.bytes.fill(2);
  const std::vector<std::uint8_t> m{1, 2, 3};
  CHECK(compute_mac(a, "X", m) == compute_mac(a, "X", m));
  CHECK(compute_mac(a, "X", m) != compute_mac(b, "X", m));
  CHECK(compute_mac(a, "X", m) != compute_mac(a, "Y", m));
  CHECK(compute_mac(a, "X", m) != compute_mac(a, "X", std::vector<std::uint8_t>{1, 2, 4}));
  CHECK(random_id() > 0);
  CHECK(random_id() != random_id());
}

TEST_CASE("auth verifier: epoch, session and counter rules, each counted") {
  Key k;
  k.bytes.fill(9);
  Verifier v(k, "CH", 77);
  const auto m1 = signed_message(k, "CH", 1);
  CHECK(v.verify(m1, 77, 100, 1) == Verdict::kOk);
  CHECK(v.verify(m1, 77, 100, 1) == Verdict::kReplayed);  // the same counter again
  CHECK(v.verify(m1, 77, 100, 2) == Verdict::kOk);
  CHECK(v.verify(m1, 78, 100, 3) == Verdict::kWrongEpoch);
  CHECK(v.verify(signed_message(k, "OTHER", 1), 77, 100, 3) == Verdict::kBadMac);
  Key wrong;
  wrong.bytes.fill(8);
  CHECK(v.verify(signed_message(wrong, "CH", 1), 77, 100, 3) == Verdict::kBadMac);
  CHECK(v.verify(std::vector<std::uint8_t>(5, 0), 77, 100, 3) == Verdict::kMalformed);
  CHECK(v.verify(m1, 77, 0, 3) == Verdict::kMalformed);  // session 0 is never valid
  CHECK(v.verify(m1, 77, 200, 1) == Verdict::kOk);       // a new session (sender restart)
  CHECK(v.verify(m1, 77, 100, 50) == Verdict::kRetiredSession);
  CHECK(v.verify(m1, 77, 200, 2) == Verdict::kOk);
  const AuthCounters& c = v.counters();
  CHECK(c.accepted == 4);
  CHECK(c.replayed == 1);
  CHECK(c.wrong_epoch == 1);
  CHECK(c.bad_mac == 2);
  CHECK(c.malformed == 2);
  CHECK(c.retired_session == 1);
  CHECK(v.epoch() == 77);
  CHECK(std::string(to_string(Verdict::kRetiredSession)) == "retired session");
}

TEST_CASE("auth signer: a fresh session, rising counters, a MAC the verifier accepts") {
  Key k;
  k.bytes.fill(3);
  Signer s(k, "CH");
  CHECK(s.session() > 0);
  CHECK(s.next_counter() == 1);
  CHECK(s.next_counter() == 2);
  std::vector<std::uint8_t> m(10 + kMacBytes, 5);
  s.sign(m);
  Verifier v(k, "CH", 1);
  CHECK(v.verify(m, 1, s.session(), 2) == Verdict::kOk);
  std::vector<std::uint8_t> tiny(3, 0);
  CHECK_THROWS_AS(s.sign(tiny), AuthError);
}
