// libFuzzer: the daemon's YAML configuration loader (daemon/src/core/config.cpp, parse_config).
// The input is the YAML text up to the first NUL byte; each NUL-separated piece after it is a
// command-line override ("dotted.key=value", as --set gives them; at most 8). Bad input must throw
// ConfigError whose message names where: the file ("fuzz.yaml: ..." or "fuzz.yaml:LINE:COL: ...")
// or the command line; any other exception, a crash or a sanitizer report is a finding. An
// accepted configuration holds the invariants the rest of the daemon relies on (ranges, the
// gamepad republishing faster than the human timeout, authenticated LCM inputs having a key, JPEG
// quality only for a video camera).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/daemon/config.hpp"

namespace dm = cahsor::daemon;

namespace {
constexpr std::string_view kName = "fuzz.yaml";

void check(bool ok) {
  if (!ok) std::abort();
}

void check_error(const dm::ConfigError& e) {
  const std::string_view what = e.what();
  const bool names_file = what.starts_with(std::string(kName) + ":");
  const bool names_cli = what.starts_with("command line");
  check((names_file || names_cli) && what.size() > kName.size() + 2);
}

void check_config(const dm::DaemonConfig& c) {
  check(c.file == kName);
  check(!c.can_uri.empty());
  check(c.control.rate_hz >= 10.0 && c.control.rate_hz <= 200.0);
  check(std::fabs(c.supervisor.control_period_s * c.control.rate_hz - 1.0) < 1e-12);
  check(c.human.gamepad_republish < c.supervisor.human_timeout);
  check(!(c.imu.enabled && c.imu.device.empty()));
  check(!(c.gps.enabled && c.gps.device.empty()));
  check(c.human.source != dm::HumanSource::kLcm || !c.auth.key_file.empty());
  check(c.fault_clear.lcm_channel.empty() || !c.auth.key_file.empty());
  check(c.fault_clear.rc_switch == cahsor::bridge::human::RcSwitch::kNone ||
        c.fault_clear.rc_switch != c.human.rc.enable_switch);
  const auto& l = c.supervisor.limits;
  for (double v : {l.max_speed_fwd_mps, l.max_speed_rev_mps, l.max_steer_rad, l.max_accel_mps2,
                   l.max_decel_mps2, l.max_jerk_mps3, l.max_steer_rate_radps, l.stop_decel_mps2})
    check(std::isfinite(v) && v >= 0.0);
  check(c.rolling_count_max_step >= 1 && c.rolling_count_max_step <= 16);
  check(c.camera.source == "video" ? c.camera.jpeg_quality >= 1 && c.camera.jpeg_quality <= 100
                                   : c.camera.jpeg_quality == 0);
}
}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = in.find('\0');
  const std::string_view text = in.substr(0, nul);
  std::vector<std::string> overrides;
  for (std::size_t p = nul; p != std::string_view::npos && overrides.size() < 8;) {
    const std::size_t q = in.find('\0', p + 1);
    overrides.emplace_back(in.substr(p + 1, q == std::string_view::npos ? q : q - p - 1));
    p = q;
  }
  try {
    check_config(dm::parse_config(text, std::string(kName), overrides));
  } catch (const dm::ConfigError& e) {
    check_error(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_config threw something other than ConfigError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
