// The world-fixed patch cache: a cell is encoded once, from the frame's best view; coarse or
// badly visible views mark it unknown; the near field stays while the vehicle moves on; far
// cells take over a slot only a ring away.
#include <catch2/catch.hpp>

#include <vector>

#include "cahsor/daemon/planner/terrain_map.hpp"

using namespace cahsor::daemon::planner;

namespace {
TerrainMapParams params() {
  TerrainMapParams p;
  p.cell_m = 0.25;
  p.side = 64;
  p.min_visible = 0.9;
  p.min_patch_pixels = 256;
  p.max_new = 4096;
  return p;
}

// A frame of a vehicle at x0 looking along +x: rows 1.5..5 m ahead every 0.25 m, columns
// -2.5..2.5 m every 0.1 m (the perception grid); pixels fall with the distance squared.
std::vector<FootprintView> frame(double x0) {
  std::vector<FootprintView> v;
  for (int r = 0; r < 15; ++r) {
    for (int c = 0; c < 51; ++c) {
      const double ahead = 1.5 + 0.25 * r;
      v.push_back({x0 + ahead, (25 - c) * 0.1, 1.0f, static_cast<float>(4000.0 / (ahead * ahead))});
    }
  }
  return v;
}
}  // namespace

TEST_CASE("TerrainMap encodes each cell once while the vehicle drives on", "[planner]") {
  TerrainMap map(params());
  std::vector<int> times(static_cast<std::size_t>(map.slots()), 0);
  int total = 0;
  for (int f = 0; f < 40; ++f) {
    const auto v = frame(0.3 * f);  // 0.3 m per frame
    const int n = map.select(v.data(), static_cast<int>(v.size()));
    for (int i = 0; i < n; ++i)
      ++times[static_cast<std::size_t>(map.selected()[i].slot)];
    map.commit();
    total += n;
    if (f > 0) CHECK(n < 15 * 51 / 4);  // only the new ground of the frame
  }
  for (int t : times)
    REQUIRE(t <= 1);
  CHECK(static_cast<std::uint64_t>(total) == map.encoded_total());
  // The near field the camera cannot see any more (under and behind the vehicle) is still
  // there: the last frame's vehicle is at 11.7 m, its grid starts at 13.2 m.
  int row = -1;
  CHECK(map.lookup(12.0, 0.0, row) == CellState::kEncoded);
  CHECK(row >= 0);
  CHECK(map.lookup(11.0, 1.0, row) == CellState::kEncoded);
}

TEST_CASE("TerrainMap: a cell marked novel is kNovel with its row, and encoded once", "[planner]") {
  TerrainMap map(params());
  const auto v = frame(0.0);
  const int n = map.select(v.data(), static_cast<int>(v.size()));
  REQUIRE(n > 2);
  const NewCell a = map.selected()[0], b = map.selected()[1];
  map.mark_novel(0);
  map.mark_novel(n);  // out of range: ignored
  map.commit();
  CHECK(map.count(CellState::kNovel) == 1);
  CHECK(map.count(CellState::kEncoded) == n - 1);
  int row = -1;
  CHECK(map.lookup(v[static_cast<std::size_t>(a.view)].x_m, v[static_cast<std::size_t>(a.view)].y_m,
                   row) == CellState::kNovel);
  CHECK(row == a.slot);
  CHECK(map.lookup(v[static_cast<std::size_t>(b.view)].x_m, v[static_cast<std::size_t>(b.view)].y_m,
                   row) == CellState::kEncoded);
  // The same view again: neither is selected again.
  CHECK(map.select(v.data(), static_cast<int>(v.size())) == 0);
}

TEST_CASE("TerrainMap: far footprints resolved too coarsely are unknown, not encoded",
          "[planner]") {
  TerrainMap map(params());
  auto v = frame(0.0);
  // With 4000 / d² pixels, footprints beyond sqrt(4000 / 256) = 3.95 m are too coarse.
  map.select(v.data(), static_cast<int>(v.size()));
  for (int i = 0; i < map.selected_count(); ++i) {
    const FootprintView& s = v[static_cast<std::size_t>(map.selected()[i].view)];
    REQUIRE(s.pixels >= 256.0f);
  }
  map.commit();
  int row = -1;
  CHECK(map.lookup(2.0, 0.0, row) == CellState::kEncoded);
  CHECK(map.lookup(4.6, 0.0, row) == CellState::kUnknown);
  CHECK(row == -1);
  CHECK(map.lookup(9.0, 0.0, row) == CellState::kNever);
  // Nearer, the same cell is resolved and encoded.
  v = frame(2.0);
  map.select(v.data(), static_cast<int>(v.size()));
  map.commit();
  CHECK(map.lookup(4.6, 0.0, row) == CellState::kEncoded);
}

TEST_CASE("TerrainMap: a footprint mostly outside the frame is unknown", "[planner]") {
  TerrainMap map(params());
  std::vector<FootprintView> v = {{1.0, 1.0, 0.5f, 1e5f}};
  CHECK(map.select(v.data(), 1) == 0);
  map.commit();
  int row = -1;
  CHECK(map.lookup(1.0, 1.0, row) == CellState::kUnknown);
}

TEST_CASE("TerrainMap picks the frame's best view of a cell", "[planner]") {
  TerrainMap map(params());
  // Three views of the cell [1, 1.25) x [0, 0.25): the most visible wins, then the most pixels.
  std::vector<FootprintView> v = {
      {1.05, 0.05, 0.95f, 900.0f}, {1.10, 0.10, 1.0f, 300.0f}, {1.20, 0.20, 1.0f, 600.0f}};
  REQUIRE(map.select(v.data(), 3) == 1);
  CHECK(map.selected()[0].view == 2);
  map.commit();
  CHECK(map.select(v.data(), 3) == 0);  // encoded once
}

TEST_CASE("TerrainMap: at most max_new cells a frame, the nearest first", "[planner]") {
  TerrainMapParams p = params();
  p.max_new = 20;
  TerrainMap map(p);
  const auto v = frame(0.0);
  REQUIRE(map.select(v.data(), static_cast<int>(v.size())) == 20);
  for (int i = 0; i < 20; ++i)
    CHECK(v[static_cast<std::size_t>(map.selected()[i].view)].x_m < 1.75);  // the first row
  map.commit();
  // The rest come with the next frames.
  CHECK(map.select(v.data(), static_cast<int>(v.size())) == 20);
}

TEST_CASE("TerrainMap: a cell a ring away takes the slot over", "[planner]") {
  TerrainMap map(params());
  std::vector<FootprintView> a = {{0.1, 0.1, 1.0f, 1e4f}};
  map.select(a.data(), 1);
  map.commit();
  int row_a = -1, row_b = -1;
  REQUIRE(map.lookup(0.1, 0.1, row_a) == CellState::kEncoded);
  std::vector<FootprintView> b = {{0.1 + 64 * 0.25, 0.1, 1.0f, 1e4f}};
  map.select(b.data(), 1);
  map.commit();
  REQUIRE(map.lookup(b[0].x_m, 0.1, row_b) == CellState::kEncoded);
  CHECK(row_b == row_a);
  CHECK(map.lookup(0.1, 0.1, row_a) == CellState::kNever);
  // Negative coordinates index the ring too.
  std::vector<FootprintView> c = {{-3.3, -7.9, 1.0f, 1e4f}};
  map.select(c.data(), 1);
  map.commit();
  int row_c = -1;
  CHECK(map.lookup(-3.3, -7.9, row_c) == CellState::kEncoded);
  double x = 0, y = 0;
  map.slot_centre(row_c, x, y);
  CHECK(x == Approx(-3.375));
  CHECK(y == Approx(-7.875));
}
