#include "cahsor/daemon/human_reader.hpp"

#include "cahsor/bridge/human/gamepad.hpp"
#include "cahsor/bridge/human/teleop_lcm.hpp"
#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

namespace human = bridge::human;

namespace {

class GamepadInput final : public HumanInput {
 public:
  GamepadInput(const human::GamepadConfig& c, const Clock& clock) : src_(c, clock) {}
  std::optional<HumanCommand> poll(int timeout_ms) override { return src_.poll(timeout_ms); }

 private:
  human::GamepadSource src_;
};

class TeleopInput final : public HumanInput {
 public:
  TeleopInput(const human::TeleopConfig& c, const Clock& clock) : src_(c, clock) {
    if (!src_.good()) log_error("LCM teleop source: %s", src_.error().c_str());
  }
  std::optional<HumanCommand> poll(int timeout_ms) override { return src_.poll(timeout_ms); }

 private:
  human::TeleopLcmSource src_;
};

}  // namespace

std::unique_ptr<HumanInput> open_human_input(const DaemonConfig& cfg,
                                             const std::optional<bridge::auth::Key>& key,
                                             std::int64_t epoch, const Clock& clock) {
  if (cfg.human.source == HumanSource::kGamepad) {
    human::GamepadConfig g;
    g.path = cfg.human.gamepad_device;
    g.max_speed_mps = cfg.supervisor.limits.max_speed_fwd_mps;
    g.max_steer_rad = cfg.supervisor.limits.max_steer_rad;
    g.republish_period = cfg.human.gamepad_republish;
    g.autonomy_button = cfg.human.gamepad_autonomy_button;  // -1 when autonomy is off
    return std::make_unique<GamepadInput>(g, clock);
  }
  if (cfg.human.source != HumanSource::kLcm) return nullptr;
  human::TeleopConfig t;
  t.enabled = true;
  t.lcm_url = cfg.telemetry.lcm_url;
  t.channel = cfg.human.lcm_channel;
  t.max_speed_mps = cfg.human.lcm_max_speed_mps;
  t.max_steer_rad = cfg.supervisor.limits.max_steer_rad;
  t.key = *key;
  t.epoch = epoch;
  return std::make_unique<TeleopInput>(t, clock);
}

bool HumanReader::step(int timeout_ms) {
  const std::optional<HumanCommand> c = input_.poll(timeout_ms);
  if (!c) return false;
  ch_.human.write(*c);
  ch_.human_ring.try_push(*c);
  ++commands_;
  return true;
}

}  // namespace cahsor::daemon
