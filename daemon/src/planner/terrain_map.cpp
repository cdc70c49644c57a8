#include "cahsor/daemon/planner/terrain_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cahsor::daemon::planner {

TerrainMap::TerrainMap(const TerrainMapParams& p) : p_(p) {
  if (p_.side < 1 || !(p_.cell_m > 0.0) || p_.max_new < 1)
    throw std::invalid_argument("TerrainMap: side, cell_m and max_new must be positive");
  const auto n = static_cast<std::size_t>(slots());
  key_ix_.assign(n, 0);
  key_iy_.assign(n, 0);
  state_.assign(n, CellState::kNever);
  cand_view_.assign(n, -1);
  cand_frame_.assign(n, 0);
  selected_.resize(n);
}

std::int32_t TerrainMap::cell_index(double m) const {
  return static_cast<std::int32_t>(std::floor(m / p_.cell_m));
}

int TerrainMap::slot_of(std::int32_t ix, std::int32_t iy) const {
  const int s = p_.side;
  const int a = ((ix % s) + s) % s, b = ((iy % s) + s) % s;
  return a * s + b;
}

CellState TerrainMap::lookup(double x_m, double y_m, int& row) const {
  row = -1;
  if (!std::isfinite(x_m) || !std::isfinite(y_m)) return CellState::kNever;
  const std::int32_t ix = cell_index(x_m), iy = cell_index(y_m);
  const int slot = slot_of(ix, iy);
  const auto u = static_cast<std::size_t>(slot);
  if (key_ix_[u] != ix || key_iy_[u] != iy) return CellState::kNever;
  if (state_[u] == CellState::kEncoded || state_[u] == CellState::kNovel) row = slot;
  return state_[u];
}

void TerrainMap::slot_centre(int slot, double& x_m, double& y_m) const {
  const auto u = static_cast<std::size_t>(slot);
  x_m = (key_ix_[u] + 0.5) * p_.cell_m;
  y_m = (key_iy_[u] + 0.5) * p_.cell_m;
}

bool TerrainMap::better(const FootprintView& a, const FootprintView& b) const {
  if (a.visible != b.visible) return a.visible > b.visible;
  return a.pixels > b.pixels;
}

int TerrainMap::select(const FootprintView* views, int n) {
  ++frame_;
  if (frame_ == 0) {  // wrapped: no stale candidate may look current
    std::fill(cand_frame_.begin(), cand_frame_.end(), 0U);
    frame_ = 1;
  }
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const FootprintView& v = views[i];
    if (!std::isfinite(v.x_m) || !std::isfinite(v.y_m)) continue;
    const std::int32_t ix = cell_index(v.x_m), iy = cell_index(v.y_m);
    const int slot = slot_of(ix, iy);
    const auto u = static_cast<std::size_t>(slot);
    const bool mine = key_ix_[u] == ix && key_iy_[u] == iy;
    const CellState st = mine ? state_[u] : CellState::kNever;
    if (st == CellState::kEncoded || st == CellState::kNovel) continue;  // encoded once
    const bool good = static_cast<double>(v.visible) >= p_.min_visible &&
                      static_cast<double>(v.pixels) >= p_.min_patch_pixels;
    if (!good) {
      if (st == CellState::kNever && cand_frame_[u] != frame_) {
        key_ix_[u] = ix;
        key_iy_[u] = iy;
        state_[u] = CellState::kUnknown;
      }
      continue;
    }
    if (cand_frame_[u] != frame_) {
      cand_frame_[u] = frame_;
      cand_view_[u] = i;
      selected_[static_cast<std::size_t>(count++)] = NewCell{i, slot, ix, iy};
    } else if (better(v, views[cand_view_[u]])) {
      cand_view_[u] = i;
    }
  }
  for (int k = 0; k < count; ++k) {
    NewCell& c = selected_[static_cast<std::size_t>(k)];
    c.view = cand_view_[static_cast<std::size_t>(c.slot)];
  }
  if (count > p_.max_new) {
    // The nearest first (the most pixels): the rollouts reach them first.
    std::nth_element(selected_.begin(), selected_.begin() + p_.max_new, selected_.begin() + count,
                     [&](const NewCell& a, const NewCell& b) {
                       return views[a.view].pixels > views[b.view].pixels;
                     });
    count = p_.max_new;
  }
  selected_n_ = count;
  return count;
}

void TerrainMap::mark_novel(int k) {
  if (k >= 0 && k < selected_n_) selected_[static_cast<std::size_t>(k)].novel = true;
}

void TerrainMap::commit() {
  for (int k = 0; k < selected_n_; ++k) {
    const NewCell& c = selected_[static_cast<std::size_t>(k)];
    const auto u = static_cast<std::size_t>(c.slot);
    key_ix_[u] = c.ix;
    key_iy_[u] = c.iy;
    state_[u] = c.novel ? CellState::kNovel : CellState::kEncoded;
  }
  encoded_total_ += static_cast<std::uint64_t>(selected_n_);
  selected_n_ = 0;
}

int TerrainMap::count(CellState s) const {
  return static_cast<int>(std::count(state_.begin(), state_.end(), s));
}

}  // namespace cahsor::daemon::planner
