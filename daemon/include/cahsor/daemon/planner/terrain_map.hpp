#pragma once
// The planner's world-fixed patch cache: square ground cells of the local ENU plane, each
// encoded once into a row of the learned model's PatchCache (models/query.hpp) and reused while
// the vehicle moves, so a frame costs only the cells it shows for the first time, and the near
// field the camera no longer sees is still there from the frames that showed it.
//
// Cells live in a ring of side x side slots indexed by the cell's integer coordinates modulo
// side: a cell keeps its slot (= its PatchCache row) until a cell side cells away needs the slot,
// i.e. the map always covers at least side x cell_m metres around the newest views. Nothing
// allocates after construction.
//
// A frame offers one view per perception grid footprint: its centre on the ground (ENU) and how
// well the frame resolves it. For each cell not encoded yet, the frame's best good view of it
// (the most visible, then the most image pixels, i.e. the nearest) is selected for encoding. A
// view with less than min_visible of its footprint in the frame, or whose footprint covers fewer
// than min_patch_pixels image pixels (a far footprint: its 64 x 64 patch would be interpolated
// from a few pixels) is not encoded; a cell seen only that way is marked kUnknown, and the planner
// treats it like a cell never seen (PlannerConfig::unknown). A cell whose encoded patch the
// caller finds novel to the model (its ψVS novelty above the threshold: the heads have not learnt
// such ground) is marked kNovel before commit(), and the planner holds its speed on it at
// PlannerConfig::novel_speed_mps instead of trusting the heads there. The patch of a cell keeps
// the orientation of the view it was cut in.

#include <cstdint>
#include <vector>

namespace cahsor::daemon::planner {

struct TerrainMapParams {
  double cell_m = 0.25;
  int side = 64;
  double min_visible = 0.9;
  double min_patch_pixels = 256.0;
  int max_new = 128;  // cells selected per frame at most (the nearest first; the rest wait)
};

// One footprint as a frame shows it.
struct FootprintView {
  double x_m = 0.0, y_m = 0.0;  // centre on the ground, ENU
  float visible = 0.0f;         // fraction of the footprint inside the frame
  float pixels = 0.0f;          // image pixels the footprint covers
};

enum class CellState : std::uint8_t {
  kNever,    // no view of it yet (or its slot went to a far cell)
  kUnknown,  // seen, but only too coarsely or too little inside the frame
  kEncoded,  // its PatchCache row holds the encoded patch
  kNovel,    // encoded too, but novel to the model (see above)
};

// A cell selected for encoding: which view of the frame, into which slot (PatchCache row).
struct NewCell {
  int view = 0;
  int slot = 0;
  std::int32_t ix = 0, iy = 0;
  bool novel = false;  // mark_novel(): kNovel at commit
};

class TerrainMap {
 public:
  explicit TerrainMap(const TerrainMapParams& p);

  const TerrainMapParams& params() const { return p_; }
  int slots() const { return p_.side * p_.side; }

  // The state of the cell under a ground point; row = its slot when kEncoded or kNovel, else -1.
  CellState lookup(double x_m, double y_m, int& row) const;
  // The centre of the cell a slot holds now (tests, telemetry).
  void slot_centre(int slot, double& x_m, double& y_m) const;

  // Selects this frame's cells to encode (see the header comment); returns their number, listed
  // by selected(). Marks coarse-only cells kUnknown. The caller encodes the views into the
  // listed rows, then commit()s.
  int select(const FootprintView* views, int n);
  const NewCell* selected() const { return selected_.data(); }
  int selected_count() const { return selected_n_; }
  // The k-th selected cell's patch is novel to the model: kNovel at commit, not kEncoded.
  void mark_novel(int k);
  // The selected cells' rows hold their patches now.
  void commit();

  // Counters since construction.
  std::uint64_t encoded_total() const { return encoded_total_; }
  int count(CellState s) const;

 private:
  int slot_of(std::int32_t ix, std::int32_t iy) const;
  std::int32_t cell_index(double m) const;
  bool better(const FootprintView& a, const FootprintView& b) const;

  TerrainMapParams p_;
  std::vector<std::int32_t> key_ix_, key_iy_;  // the cell each slot holds
  std::vector<CellState> state_;
  std::vector<std::int32_t> cand_view_;    // this frame's best view per slot
  std::vector<std::uint32_t> cand_frame_;  // the frame cand_view_ belongs to
  std::vector<NewCell> selected_;          // capacity slots()
  int selected_n_ = 0;
  std::uint32_t frame_ = 0;
  std::uint64_t encoded_total_ = 0;
};

}  // namespace cahsor::daemon::planner
