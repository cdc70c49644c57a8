// The paper's labels from sensor samples (models/features/labels.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "cahsor/features/labels.hpp"

using cahsor::features::mean_abs_rate;

TEST_CASE("labels: mean |rate| over the window (t_end - w, t_end], the truth's statistic") {
  // 200 Hz, x = a triangle wave of slope +-4 per second: |rate| is 4 everywhere.
  std::vector<double> t, x;
  for (int i = 0; i < 400; ++i) {
    t.push_back(i * 0.005);
    const double ph = std::fmod(i * 0.005, 1.0);
    x.push_back(ph < 0.5 ? 4 * ph : 4 * (1 - ph));
  }
  double r = 0;
  REQUIRE(mean_abs_rate(t, x, 1.0, 0.1, r));
  CHECK(r == Approx(4.0));
  // A step of 1 inside the window: one difference of 1 / dt among the 20.
  std::vector<double> s(400, 0.0);
  for (int i = 150; i < 400; ++i)
    s[static_cast<std::size_t>(i)] = 1.0;
  REQUIRE(mean_abs_rate(t, s, 0.8, 0.1, r));
  CHECK(r == Approx(200.0 / 20.0));
  // Samples at exactly t_end - w are outside, at t_end inside (as the simulator's truth).
  REQUIRE(mean_abs_rate(t, s, 0.85, 0.1, r));  // window (0.75, 0.85]: the step is at 0.75
  CHECK(r == Approx(0.0));
  REQUIRE(mean_abs_rate(t, s, 0.845, 0.1, r));  // window (0.745, 0.845]
  CHECK(r == Approx(10.0));
  // Nothing in the window, or no sample before it.
  CHECK_FALSE(mean_abs_rate(t, s, -1.0, 0.1, r));
  REQUIRE(mean_abs_rate(t, s, 0.0, 0.1, r) == false);
}
