#pragma once
// Shared pieces of the planner tests: a planner configuration, a fake predictor that marks chosen
// cells infeasible, and a map whose cells are all encoded over a rectangle.
#include <cmath>
#include <functional>

#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/planner/mppi.hpp"
#include "cahsor/daemon/planner/terrain_map.hpp"

namespace planner_rig {

using namespace cahsor::daemon;
using namespace cahsor::daemon::planner;

inline PlannerConfig config() {
  PlannerConfig c;
  c.samples = 550;
  c.steps = 8;
  c.max_speed_mps = 3.0;
  c.seed = 7;
  return c;
}

inline AckermannParams hunter() {
  AckermannParams p;
  p.max_steer_rad = 0.38;
  p.max_steer_rate_radps = 1.2;
  return p;
}

// Every cell of [x0, x1] x [y0, y1] encoded (views at each cell centre, well resolved); those
// where `novel` holds marked novel to the model.
inline void encode_rect(TerrainMap& map, double x0, double x1, double y0, double y1,
                        const std::function<bool(double, double)>& novel = {}) {
  const double c = map.params().cell_m;
  std::vector<FootprintView> v;
  for (double x = x0 + c / 2; x < x1; x += c) {
    for (double y = y0 + c / 2; y < y1; y += c)
      v.push_back({x, y, 1.0f, 1e6f});
  }
  std::size_t done = 0;
  while (done < v.size()) {
    const int n = static_cast<int>(std::min<std::size_t>(v.size() - done, 4096));
    const int k = map.select(v.data() + done, n);
    for (int j = 0; novel && j < k; ++j) {
      const FootprintView& f = v[done + static_cast<std::size_t>(map.selected()[j].view)];
      if (novel(f.x_m, f.y_m)) map.mark_novel(j);
    }
    map.commit();
    done += static_cast<std::size_t>(n);
  }
}

// Predicts sliding 10 m/s on the cells `blocked` says are blocked, 0 elsewhere; counts queries.
class TablePredictor final : public StepPredictor {
 public:
  TablePredictor(const TerrainMap& map, std::function<bool(double, double)> blocked)
      : map_(map), blocked_(std::move(blocked)) {}
  cahsor::models::QueryStatus predict(const cahsor::models::Query* q, int n, float* out) override {
    calls++;
    queries += n;
    for (int i = 0; i < n; ++i) {
      double x = 0, y = 0;
      map_.slot_centre(q[i].patch, x, y);
      out[3 * i] = blocked_(x, y) ? 10.0f : 0.0f;
      out[3 * i + 1] = 0.0f;
      out[3 * i + 2] = 0.0f;
    }
    return {};
  }
  int calls = 0;
  long queries = 0;

 private:
  const TerrainMap& map_;
  std::function<bool(double, double)> blocked_;
};

}  // namespace planner_rig
