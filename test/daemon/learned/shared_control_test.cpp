// The shared-control filter on the shipped weights and on the golden generator's random weights:
// its choice against a brute-force evaluation with the plain heads (Model::heads), the outcomes
// (passed, adjusted, no feasible, bypass, fault), the representation halves it reads, the
// command history, novelty, and no allocation in filter() after construction.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/topics.hpp"
#include "cahsor/models/networks.hpp"
#include "shared_control_filter.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
namespace m = cahsor::models;

namespace {

const std::string kShipped = CAHSOR_SHIPPED_WEIGHTS_FILE;
const std::string kRandom = std::string(CAHSOR_BINARY_DIR) + "/models_golden/weights_seed7.cahw";
constexpr float kLoose = 1e9f;

// Each file loaded once per process, and only where a test uses it (ASan makes a load slow).
const m::Model& model(const std::string& path) {
  if (path == kShipped) {
    static const m::Model shipped = m::Model::load(kShipped);
    return shipped;
  }
  static const m::Model random = m::Model::load(kRandom);
  return random;
}

SharedControlConfig config(float sliding, float roll, float bump) {
  SharedControlConfig c;
  c.limits = {sliding, roll, bump};
  c.novelty_thresholds = {50.0f, 25.0f, 50.0f};
  c.max_steer_rad = 0.38;
  c.speed_scale_mps = 3.0;
  c.steer_scale_rad = 0.38;
  return c;
}

// Each half L2-normalised, as the encoders output ψVS and ψI.
RepresentationTopic representation(MonoTime now, unsigned seed) {
  RepresentationTopic r;
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int half = 0; half < 2; ++half) {
    float* p = r.psi + half * m::kRep;
    double n2 = 0.0;
    for (int i = 0; i < m::kRep; ++i) {
      p[i] = g(rng);
      n2 += static_cast<double>(p[i]) * static_cast<double>(p[i]);
    }
    const float inv = static_cast<float>(1.0 / std::sqrt(n2));
    for (int i = 0; i < m::kRep; ++i)
      p[i] *= inv;
  }
  r.vs_stamp = r.vs_t = r.i_stamp = now - std::chrono::milliseconds{20};
  r.seq = 7;
  r.novelty_vs = r.novelty_vsi = 30.0f;
  r.novelty_i = 15.0f;
  return r;
}

struct Rig {
  ManualClock clock;
  const m::Model& mdl;
  SharedControlFilter f;
  RepresentationTopic rep;
  FilterContext ctx;
  ClampReasons reasons;
  Rig(const std::string& path, const SharedControlConfig& c, unsigned seed = 1)
      : mdl(model(path)), f(mdl, c, clock), rep(representation(clock.now(), seed)) {
    ctx.now = clock.now();
    ctx.speed_cap_mps = 3.0;
    ctx.representation = Representation::kVsi;
    ctx.representation_data = &rep;
    f.reset(Command{1.8, 0.08});
    f.sent(Command{1.9, 0.09});
    f.sent(Command{2.0, 0.1});
  }
  Command run(const Command& u) {
    reasons.clear();
    return f.filter(u, ctx, reasons);
  }
};

m::HeadSet set_of(Representation r) {
  return r == Representation::kVs  ? m::HeadSet::kVs
         : r == Representation::kI ? m::HeadSet::kI
                                   : m::HeadSet::kVsi;
}

// Plain heads (FORMAT.md §3.6 as written) on every candidate of the filter's last grid.
std::vector<float> brute_force(const Rig& r, Representation kind) {
  const int n = r.f.candidates();
  const m::HeadSet set = set_of(kind);
  const int rs = m::head_rep_size(set);
  const float* psi = kind == Representation::kI ? r.rep.psi + m::kRep : r.rep.psi;
  std::vector<float> reps(static_cast<std::size_t>(n) * rs), cmd(static_cast<std::size_t>(n) * 8);
  for (int i = 0; i < n; ++i) {
    std::copy_n(psi, rs, reps.data() + static_cast<std::size_t>(i) * rs);
    float* c = cmd.data() + static_cast<std::size_t>(i) * 8;
    c[0] = r.f.candidate_grid()[2 * i];
    c[1] = r.f.candidate_grid()[2 * i + 1];
    for (int k = 0; k < m::kCmdHistory; ++k) {
      c[2 + 2 * k] = r.f.history().last[k].v;
      c[3 + 2 * k] = r.f.history().last[k].steer;
    }
  }
  std::vector<float> out(static_cast<std::size_t>(n) * 3);
  m::Workspace ws(r.mdl, n);
  r.mdl.heads(set, reps.data(), cmd.data(), n, out.data(), ws);
  return out;
}

double distance2(const Rig& r, int i, const Command& h) {
  const double dv = (static_cast<double>(r.f.candidate_grid()[2 * i]) - h.speed_mps) / 3.0;
  const double dd = (static_cast<double>(r.f.candidate_grid()[2 * i + 1]) - h.steer_rad) / 0.38;
  return dv * dv + dd * dd;
}

// Limits under which the human's command (index `human`) is infeasible on one head and about
// half of the commands below it on that head are feasible; the other heads unconstrained.
std::array<float, 3> limits_binding(const std::vector<float>& y, int human, int& head) {
  const int n = static_cast<int>(y.size() / 3);
  double best_frac = 0.0;
  head = -1;
  for (int h = 0; h < 3; ++h) {
    int below = 0;
    for (int i = 0; i < n; ++i)
      below += std::fabs(y[3 * i + h]) < std::fabs(y[3 * human + h]);
    const double frac = static_cast<double>(below) / n;
    if (frac > best_frac) best_frac = frac, head = h;
  }
  REQUIRE(head >= 0);
  std::vector<float> mags;
  for (int i = 0; i < n; ++i)
    mags.push_back(std::fabs(y[3 * i + head]));
  std::sort(mags.begin(), mags.end());
  std::array<float, 3> lim{kLoose, kLoose, kLoose};
  lim[head] = mags[static_cast<std::size_t>(best_frac * n / 2)];
  return lim;
}

}  // namespace

TEST_CASE("SharedControlFilter: grid, feasible human command passes unchanged", "[filter]") {
  const std::string path = GENERATE(kShipped, kRandom);
  INFO(path);
  Rig r(path, config(kLoose, kLoose, kLoose));
  CHECK(r.f.candidates() >= 1000);
  const Command u{2.0, 0.1};
  const Command out = r.run(u);
  CHECK(out == u);  // bit-identical
  const FilterDecision& d = r.f.decision();
  CHECK(d.outcome == FilterOutcome::kPassed);
  CHECK(d.binding == Binding::kNone);
  CHECK(d.candidates == 1);  // the human's command alone: feasible, so it is the argmin
  CHECK(d.feasible == 1);
  CHECK(d.representation == Representation::kVsi);
  CHECK(d.t == r.ctx.now);
  CHECK(r.reasons.size() == 0);
  CHECK(r.f.fault().code == ReasonCode::kNone);
  // The grid: row 0 at the human's speed, the last row a standstill, centre column its steering.
  const int ns = r.f.config().steer_candidates;
  const float* g = r.f.candidate_grid();
  CHECK(g[2 * (ns / 2)] == 2.0f);
  CHECK(g[2 * (ns / 2) + 1] == 0.1f);
  CHECK(g[2 * (r.f.candidates() - 1)] == 0.0f);
  for (int i = 0; i < r.f.candidates(); ++i) {
    CHECK(g[2 * i] >= 0.0f);
    CHECK(g[2 * i] <= 2.0f);
    CHECK(std::fabs(g[2 * i + 1]) <= 0.38f + 1e-6f);
  }
  // The prediction is the plain heads' (factorised path, FORMAT.md §3.6).
  const std::vector<float> y = brute_force(r, Representation::kVsi);
  for (int h = 0; h < 3; ++h) {
    const float yh = y[3 * (ns / 2) + h];
    CHECK(std::fabs(d.predicted_human[h] - yh) <= 2e-4f * std::max(1.0f, std::fabs(yh)));
    CHECK(d.predicted_chosen[h] == d.predicted_human[h]);
  }
}

TEST_CASE("SharedControlFilter: an infeasible command gives the nearest feasible candidate",
          "[filter]") {
  const std::string path = GENERATE(kShipped, kRandom);
  const Representation kind =
      GENERATE(Representation::kVsi, Representation::kVs, Representation::kI);
  INFO(path << " " << to_string(kind));
  const Command u{2.2, -0.05};
  Rig probe(path, config(kLoose, kLoose, kLoose));
  probe.ctx.representation = kind;
  probe.run(u);
  const int human = probe.f.config().steer_candidates / 2;
  const std::vector<float> y = brute_force(probe, kind);
  int head = -1;
  const std::array<float, 3> lim = limits_binding(y, human, head);

  Rig r(path, config(lim[0], lim[1], lim[2]));
  r.ctx.representation = kind;
  const Command out = r.run(u);
  const FilterDecision& d = r.f.decision();
  REQUIRE(d.outcome == FilterOutcome::kAdjusted);
  CHECK(static_cast<int>(d.binding) == head + 1);
  CHECK(r.reasons.contains(ReasonCode::kFilterAdjusted));
  CHECK(d.chosen == out);
  CHECK(d.candidates == r.f.candidates() + 1);  // the human's, then the grid
  CHECK(std::fabs(out.speed_mps) <= 2.2);
  for (int i = 0; i < 3 * r.f.candidates(); ++i)  // every candidate as the plain heads say
    REQUIRE(std::fabs(r.f.predictions()[i] - y[i]) <= 2e-4f * std::max(1.0f, std::fabs(y[i])));
  // Brute force: the chosen command is feasible by the plain heads (within their agreement),
  // and no command the plain heads call clearly feasible is nearer.
  int chosen = -1;
  for (int i = 0; i < r.f.candidates(); ++i) {
    if (r.f.candidate_grid()[2 * i] == static_cast<float>(out.speed_mps) &&
        r.f.candidate_grid()[2 * i + 1] == static_cast<float>(out.steer_rad))
      chosen = i;
  }
  REQUIRE(chosen >= 0);
  CHECK(std::fabs(y[3 * chosen + head]) <= lim[head] * (1.0f + 1e-4f));
  const double best = distance2(r, chosen, Command{2.2, -0.05});
  int feasible = 0;
  for (int i = 0; i < r.f.candidates(); ++i) {
    const bool clearly = std::fabs(y[3 * i + head]) < lim[head] * (1.0f - 1e-4f);
    feasible += std::fabs(y[3 * i + head]) <= lim[head];
    if (clearly) CHECK(distance2(r, i, Command{2.2, -0.05}) >= best - 1e-6);
  }
  CHECK(std::abs(d.feasible - feasible) <= 2);
  for (int h = 0; h < 3; ++h)
    CHECK(d.predicted_chosen[h] == Approx(y[3 * chosen + h]).epsilon(1e-3).margin(1e-3));
}

TEST_CASE("SharedControlFilter: nothing feasible gives the slowest safe command, a stop",
          "[filter]") {
  const std::string path = GENERATE(kShipped, kRandom);
  INFO(path);
  Rig r(path, config(1e-7f, 1e-7f, 1e-7f));
  const Command out = r.run(Command{2.5, 0.2});
  const FilterDecision& d = r.f.decision();
  REQUIRE(d.outcome == FilterOutcome::kNoFeasible);
  CHECK(d.feasible == 0);
  CHECK(out.speed_mps == 0.0);
  CHECK(r.reasons.contains(ReasonCode::kFilterNoFeasible));
  CHECK(d.binding != Binding::kNone);
  // Its steering: the standstill row's candidate closest to the limits.
  const int ns = r.f.config().steer_candidates, row = r.f.candidates() - ns;
  auto worst = [&](int i) {
    float w = 0.0f;
    for (int h = 0; h < 3; ++h)
      w = std::max(w, std::fabs(r.f.predictions()[3 * i + h]) / 1e-7f);
    return w;
  };
  float least = std::numeric_limits<float>::infinity();
  for (int j = 0; j < ns; ++j)
    least = std::min(least, worst(row + j));
  int chosen = -1;
  for (int j = 0; j < ns; ++j)
    if (r.f.candidate_grid()[2 * (row + j) + 1] == static_cast<float>(out.steer_rad)) chosen = j;
  REQUIRE(chosen >= 0);
  CHECK(worst(row + chosen) == least);
  CHECK(r.f.fault().code == ReasonCode::kNone);  // the model judged: no fault
}

TEST_CASE("SharedControlFilter: each representation kind reads its half of psi", "[filter]") {
  const std::string path = GENERATE(kShipped, kRandom);
  INFO(path);
  Rig r(path, config(kLoose, kLoose, kLoose));
  const Command u{1.5, 0.0};
  // ψI poisoned: VS works, VSI and I fault.
  Rig vs(path, config(kLoose, kLoose, kLoose));
  vs.rep.psi[m::kRep + 3] = std::numeric_limits<float>::quiet_NaN();
  vs.ctx.representation = Representation::kVs;
  CHECK(vs.run(u) == u);
  CHECK(vs.f.decision().outcome == FilterOutcome::kPassed);
  CHECK(vs.f.fault().code == ReasonCode::kNone);
  vs.ctx.representation = Representation::kI;
  CHECK(vs.run(u) == u);
  CHECK(vs.f.decision().outcome == FilterOutcome::kFault);
  CHECK(vs.f.fault().code == ReasonCode::kFilterModelFault);
  CHECK(vs.reasons.contains(ReasonCode::kFilterModelFault));
  vs.ctx.representation = Representation::kVsi;
  CHECK(vs.run(u) == u);
  CHECK(vs.f.decision().outcome == FilterOutcome::kFault);
  // ψVS poisoned: I works (on ψI: the whole grid as the plain I heads say), VS faults.
  Rig in(path, config(1e-7f, 1e-7f, 1e-7f));
  in.rep.psi[5] = std::numeric_limits<float>::infinity();
  in.ctx.representation = Representation::kI;
  CHECK(in.run(u).speed_mps == 0.0);
  CHECK(in.f.decision().outcome == FilterOutcome::kNoFeasible);
  CHECK(in.f.fault().code == ReasonCode::kNone);
  const std::vector<float> y = brute_force(in, Representation::kI);
  for (int i = 0; i < 3 * in.f.candidates(); ++i)
    REQUIRE(std::fabs(in.f.predictions()[i] - y[i]) <= 2e-4f * std::max(1.0f, std::fabs(y[i])));
  in.ctx.representation = Representation::kVs;
  in.run(u);
  CHECK(in.f.decision().outcome == FilterOutcome::kFault);
  // A fault clears once the model judges again.
  in.ctx.representation = Representation::kI;
  in.run(u);
  CHECK(in.f.fault().code == ReasonCode::kNone);
  // Novelty not finite: a fault too.
  Rig nov(path, config(kLoose, kLoose, kLoose));
  nov.rep.novelty_vsi = std::numeric_limits<float>::quiet_NaN();
  CHECK(nov.run(u) == u);
  CHECK(nov.f.fault().code == ReasonCode::kFilterModelFault);
}

TEST_CASE("SharedControlFilter: no representation, stale or absent data pass through", "[filter]") {
  Rig r(kRandom, config(1e-7f, 1e-7f, 1e-7f));  // would stop anything it judged
  const Command u{2.0, 0.1};
  r.ctx.representation = Representation::kNone;  // the supervisor caps
  CHECK(r.run(u) == u);
  CHECK(r.f.decision().outcome == FilterOutcome::kBypass);
  CHECK(r.reasons.size() == 0);
  CHECK(r.f.fault().code == ReasonCode::kNone);

  r.ctx.representation = Representation::kVsi;
  r.ctx.representation_data = nullptr;
  CHECK(r.run(u) == u);
  CHECK(r.f.decision().outcome == FilterOutcome::kBypass);
  CHECK(r.reasons.contains(ReasonCode::kFilterBypass));
  CHECK(r.f.fault().code == ReasonCode::kFilterBypass);

  r.ctx.representation_data = &r.rep;
  r.rep.i_stamp = MonoTime{};  // ψI never computed: VSI cannot run, VS can
  CHECK(r.run(u) == u);
  CHECK(r.f.fault().code == ReasonCode::kFilterBypass);
  r.ctx.representation = Representation::kVs;
  r.run(u);
  CHECK(r.f.decision().outcome == FilterOutcome::kNoFeasible);
  CHECK(r.f.fault().code == ReasonCode::kNone);

  // A fresh prediction's ψVS cut from an older frame is fresh: the footprint at t + Δ is seen in
  // frames up to seconds before t; ψVS is as old as t (vs_t), not as its frame.
  r.rep.vs_stamp = r.rep.vs_t - std::chrono::milliseconds{1500};
  r.run(u);
  CHECK(r.f.fault().code == ReasonCode::kNone);
  r.ctx.now = r.rep.vs_t + std::chrono::milliseconds{501};  // older than max_age
  CHECK(r.run(u) == u);
  CHECK(r.f.decision().outcome == FilterOutcome::kBypass);
  CHECK_THAT(std::string(r.f.fault().view()), Catch::Matchers::Contains("stale"));
}

TEST_CASE("SharedControlFilter: novelty above its threshold is reported", "[filter]") {
  Rig r(kShipped, config(kLoose, kLoose, kLoose));
  r.run(Command{1.0, 0.0});
  CHECK_FALSE(r.f.novelty_high());
  CHECK(r.f.decision().novelty == 30.0f);
  CHECK(r.f.decision().novelty_threshold == 50.0f);
  r.rep.novelty_vsi = 60.0f;
  r.run(Command{1.0, 0.0});
  CHECK(r.f.novelty_high());
  CHECK(r.f.decision().outcome == FilterOutcome::kPassed);  // still filters
  r.ctx.representation = Representation::kI;                // threshold of ψI: 25, its score 15
  r.run(Command{1.0, 0.0});
  CHECK_FALSE(r.f.novelty_high());
  r.f.reset(Command{});
  CHECK_FALSE(r.f.novelty_high());
}

TEST_CASE("SharedControlFilter: the command history is the commands sent, newest first",
          "[filter]") {
  Rig r(kRandom, config(1e-7f, 1e-7f, 1e-7f));  // nothing feasible: every candidate evaluated
  CHECK(r.f.history().last[0].v == 2.0f);
  CHECK(r.f.history().last[1].v == 1.9f);
  CHECK(r.f.history().last[2].v == 1.8f);
  r.f.sent(Command{2.1, 0.0});
  CHECK(r.f.history().last[0].v == 2.1f);
  CHECK(r.f.history().last[2].v == 1.9f);
  r.run(Command{2.0, 0.1});
  const std::vector<float> y = brute_force(r, Representation::kVsi);  // uses history()
  for (int i = 0; i < 3 * r.f.candidates(); ++i)
    REQUIRE(std::fabs(r.f.predictions()[i] - y[i]) <= 2e-4f * std::max(1.0f, std::fabs(y[i])));
  r.f.reset(Command{0.5, -0.2});
  for (const auto& h : r.f.history().last)
    CHECK((h.v == 0.5f && h.steer == -0.2f));
  // A new representation (new seq) and the new history: the predictions follow both.
  const RepresentationTopic next = representation(r.ctx.now, 99);
  std::copy_n(next.psi, 2 * m::kRep, r.rep.psi);
  ++r.rep.seq;
  r.run(Command{2.0, 0.1});
  const std::vector<float> y2 = brute_force(r, Representation::kVsi);
  for (int i = 0; i < 3 * r.f.candidates(); ++i)
    REQUIRE(std::fabs(r.f.predictions()[i] - y2[i]) <= 2e-4f * std::max(1.0f, std::fabs(y2[i])));
}

TEST_CASE("SharedControlFilter: the cap and steering limit bound the candidates", "[filter]") {
  Rig r(kRandom, config(kLoose, kLoose, kLoose));
  r.ctx.speed_cap_mps = 1.0;
  const Command u{3.0, 0.5};
  CHECK(r.run(u) == u);  // feasible at the cap: unchanged (the envelope clamps it)
  const int ns = r.f.config().steer_candidates;
  CHECK(r.f.candidate_grid()[2 * (ns / 2)] == 1.0f);
  CHECK(r.f.candidate_grid()[2 * (ns / 2) + 1] == 0.38f);
  const Command back{-0.8, 0.0};
  r.run(back);
  CHECK(r.f.candidate_grid()[0] == -0.8f);  // reverse: toward zero from the human's speed
}

TEST_CASE("SharedControlFilter: no allocation in filter() after construction", "[filter][alloc]") {
  Rig r(kShipped, config(kLoose, 15.0f, kLoose));
  r.run(Command{2.0, 0.1});  // first call: nothing lazily sized either
  const std::uint64_t before = thread_allocations();
  for (int i = 0; i < 20; ++i) {
    r.ctx.now += std::chrono::milliseconds{1};
    r.run(Command{0.1 * i, 0.02 * i - 0.2});
    r.f.sent(r.f.decision().chosen);
  }
  r.ctx.representation = Representation::kI;
  r.run(Command{1.0, 0.0});
  r.rep.psi[0] = std::numeric_limits<float>::quiet_NaN();
  ++r.rep.seq;  // new data (a cached product of the old ψ would hide it)
  r.ctx.representation = Representation::kVsi;
  r.run(Command{1.0, 0.0});
  r.f.reset(Command{});
  const std::uint64_t allocations = thread_allocations() - before;
  CHECK(allocations == 0);
  CHECK(r.f.fault().code == ReasonCode::kNone);  // reset cleared it
}
