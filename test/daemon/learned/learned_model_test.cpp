// Start-up of the learned parts: model.weights loaded and checked (the head set each user needs),
// cahsord's refusal names the configuration file, the key and the weight file; filter.* resolved
// against the file.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "cahsor/daemon/config.hpp"
#include "file_bytes.hpp"
#include "learned_model.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using Catch::Matchers::Contains;

namespace {

const std::string kShipped = CAHSOR_SHIPPED_WEIGHTS_FILE;
const std::string kRandom = std::string(CAHSOR_BINARY_DIR) + "/models_golden/weights_seed7.cahw";

DaemonConfig config_with(const std::string& weights, bool allow_random = false) {
  DaemonConfig c;
  c.file = "profile.yaml";
  c.filter.enabled = true;
  c.model.weights = weights;
  c.model.allow_random = allow_random;
  c.supervisor.control_period_s = 0.02;
  c.supervisor.limits.max_speed_fwd_mps = 3.0;
  c.supervisor.limits.max_steer_rad = 0.38;
  return c;
}

std::string refusal(const DaemonConfig& c) {
  try {
    load_model(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(loaded)";
}

}  // namespace

TEST_CASE("load_model: the shipped weights load; the filter's defaults come from the file",
          "[filter]") {
  DaemonConfig c = config_with(kShipped);
  const auto m = load_model(c);
  REQUIRE(m != nullptr);
  CHECK(m->variant() == "tron");
  SharedControlConfig s = shared_control_config(c, *m);
  for (int h = 0; h < 3; ++h)
    CHECK(s.limits[h] == m->metadata().label_default_thresholds[h]);
  CHECK(s.novelty_thresholds[2] ==
        m->metadata().novelty_model(models::HeadSet::kVsi).default_threshold());
  CHECK(s.speed_candidates * s.steer_candidates >= 1000);
  CHECK(s.max_steer_rad == 0.38);
  c.filter.max_roll_radps2 = 9.5;
  c.filter.novelty_i = 12.0;
  s = shared_control_config(c, *m);
  CHECK(s.limits[1] == 9.5f);
  CHECK(s.limits[0] == m->metadata().label_default_thresholds[0]);
  CHECK(s.novelty_thresholds[1] == 12.0f);
}

TEST_CASE("load_model: cahsord refuses a bad, random or mismatched weight file by name",
          "[filter]") {
  CHECK_THAT(refusal(config_with(kRandom)), Contains("profile.yaml: model.weights: " + kRandom) &&
                                                Contains("random test weights"));
  CHECK(refusal(config_with(kRandom, true)) == "(loaded)");  // the test key

  CHECK_THAT(refusal(config_with("/nonexistent/w.cahw")),
             Contains("profile.yaml: model.weights: ") && Contains("/nonexistent/w.cahw"));
  // A damaged copy: the loader's message (file, what) behind the key.
  const std::string bad = std::string(CAHSOR_BINARY_DIR) + "/learned_model_test_bad.cahw";
  {
    std::vector<char> bytes = cahsor::test::file_bytes(kShipped);
    bytes[bytes.size() / 2] ^= 0x5A;
    std::ofstream(bad, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  CHECK_THAT(refusal(config_with(bad)), Contains("model.weights: ") && Contains(bad));
  std::remove(bad.c_str());

  DaemonConfig fast = config_with(kShipped);
  fast.supervisor.control_period_s = 0.01;  // control.rate_hz 100: the history spacing differs
  CHECK_THAT(refusal(fast), Contains("trained with commands 0.0200 s apart"));

  DaemonConfig none = config_with("");
  CHECK_THAT(refusal(none), Contains("model.weights: not set"));
}

TEST_CASE("load_model: a file with the vs heads only serves the planner, not the filter",
          "[filter]") {
  const std::string e2e = CAHSOR_E2E_VS_WEIGHTS_FILE;
  DaemonConfig filter = config_with(e2e);
  CHECK_THAT(refusal(filter), Contains("profile.yaml: model.weights: " + e2e) &&
                                  Contains("variant 'end-to-end-vs'") &&
                                  Contains("no trained vsi heads: the shared-control filter"));
  DaemonConfig planner = config_with(e2e);
  planner.filter.enabled = false;
  planner.planner.enabled = true;
  planner.planner.mode = PlannerMode::kCahsor;
  const auto m = load_model(planner);
  REQUIRE(m != nullptr);
  CHECK(m->variant() == "end-to-end-vs");
  CHECK(m->metadata().has_head_set(models::HeadSet::kVs));
  CHECK_FALSE(m->metadata().has_head_set(models::HeadSet::kVsi));
  // The shipped TRON file serves both.
  DaemonConfig both = config_with(kShipped);
  both.planner = planner.planner;
  CHECK(refusal(both) == "(loaded)");
}
