// The dataset builder on simulator recordings with the truth channel removed (make_logs.sh makes
// them), checked against that truth: the shards' schema and hashes, determinism, the pose track
// and the labels against the truth, the views, the flags, and damaged logs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "cahsor/dataset/dataset.hpp"
#include "cahsor/dataset/load_config.hpp"
#include "cahsor/dataset/npy.hpp"
#include "cahsor/dataset/samples.hpp"
#include "cahsor/features/patch.hpp"
#include "cahsor/models/json.hpp"
#include "cahsor/sim_truth_t.hpp"
#include "truth_check.hpp"

namespace fs = std::filesystem;
using namespace cahsor::dataset;
using cahsor::models::JsonValue;

namespace {

const std::string kLogs = CAHSOR_DATASET_LOGS;
const std::string kSource = CAHSOR_SOURCE_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

JsonValue manifest(const std::string& dir) {
  return cahsor::models::parse_json(slurp(fs::path(dir) / "manifest.json"));
}

template <typename T>
std::vector<T> load(const fs::path& p) {
  const NpyArray a = read_npy(p.string());
  std::vector<T> v(a.data.size() / sizeof(T));
  std::memcpy(v.data(), a.data.data(), v.size() * sizeof(T));
  return v;
}

// Every shard's array `name`, concatenated in shard order.
template <typename T>
std::vector<T> concat(const std::string& dir, const std::string& name) {
  std::vector<fs::path> shards;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) shards.push_back(e.path());
  std::sort(shards.begin(), shards.end());
  std::vector<T> out;
  for (const auto& s : shards) {
    const auto v = load<T>(s / (name + ".npy"));
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

DatasetConfig sim_config() {
  return load_dataset_config(kSource + "/config/sim.yaml", "");
}

// The per-sample shape of every array, as tools/dataset/README.md documents it (max_views 3,
// 400 IMU samples).
const std::map<std::string, std::pair<std::string, std::vector<std::uint64_t>>>& schema() {
  static const std::map<std::string, std::pair<std::string, std::vector<std::uint64_t>>> k = {
      {"patches", {"|u1", {3, 3, 64, 64}}},
      {"view_count", {"|u1", {}}},
      {"view_visible", {"<f4", {3}}},
      {"view_age_s", {"<f4", {3}}},
      {"view_frame_seq", {"<i8", {3}}},
      {"accel", {"<f4", {400, 3}}},
      {"gyro", {"<f4", {400, 3}}},
      {"velocity", {"<f4", {2}}},
      {"command", {"<f4", {8}}},
      {"labels", {"<f4", {3}}},
      {"flags", {"<u4", {}}},
      {"time_s", {"<f8", {}}},
      {"sample_index", {"<i8", {}}},
      {"pose", {"<f8", {2, 5}}}};
  return k;
}

// The simulator's IMU noise (config/sim/sensors.yaml) and the noise floor it leaves on a label:
// the mean of |n_i - n_{i-1}| / dt for white noise of sigma per sample is 2 sigma / (dt sqrt(pi)).
double noise_floor(double sigma) {
  return 2.0 * sigma / (0.005 * std::sqrt(3.14159265358979323846));
}

}  // namespace

TEST_CASE("dataset: shards follow the documented schema, the manifest's hashes hold", "[dataset]") {
  const std::string dir = kLogs + "/collect_a";
  const JsonValue m = manifest(dir);
  CHECK(m.find("format")->string() == "cahsor-dataset");
  CHECK(m.find("format_version")->number() == kFormatVersion);
  const JsonValue* logs = m.find("logs");
  REQUIRE(logs->items().size() == 1);
  const JsonValue& log = logs->items()[0];
  CHECK(log.find("file")->string() == "collect.lcmlog");
  CHECK_FALSE(log.find("damaged")->boolean());
  const std::string raw = slurp(kLogs + "/collect.lcmlog");
  CHECK(log.find("sha256")->string() ==
        sha256_hex(reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size()));
  const auto samples = static_cast<std::uint64_t>(m.find("samples")->number());
  // 30 s at 10 Hz, less the first 2 s (the IMU window) and the last 0.4 s (the horizon).
  CHECK(samples >= 270);
  CHECK(samples <= 280);
  std::uint64_t total = 0;
  for (const JsonValue& shard : m.find("shards")->items()) {
    const auto n = static_cast<std::uint64_t>(shard.find("samples")->number());
    CHECK(static_cast<std::uint64_t>(shard.find("first_sample")->number()) == total);
    total += n;
    const JsonValue* files = shard.find("files");
    REQUIRE(files->keys().size() == schema().size());
    for (std::size_t i = 0; i < files->keys().size(); ++i) {
      const std::string& name = files->keys()[i];
      INFO(name);
      CHECK(name == shard_arrays()[i] + ".npy");
      const fs::path p = fs::path(dir) / shard.find("dir")->string() / name;
      const std::string bytes = slurp(p);
      const JsonValue& f = files->items()[i];
      CHECK(f.find("bytes")->number() == static_cast<double>(bytes.size()));
      CHECK(f.find("sha256")->string() ==
            sha256_hex(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
      const auto& [descr, per] = schema().at(shard_arrays()[i]);
      const NpyArray a = read_npy(p.string());
      CHECK(a.descr == descr);
      CHECK(f.find("dtype")->string() == descr);
      std::vector<std::uint64_t> shape = {n};
      shape.insert(shape.end(), per.begin(), per.end());
      CHECK(a.shape == shape);
    }
  }
  CHECK(total == samples);
  // Ordered, regular sample times on the 0x111 ticks, indices counting up.
  const auto t = concat<double>(dir, "time_s");
  const auto idx = concat<std::int64_t>(dir, "sample_index");
  for (std::size_t i = 1; i < t.size(); ++i) {
    CHECK(t[i] - t[i - 1] == Approx(0.1).margin(0.021));
    CHECK(idx[i] == idx[i - 1] + 1);
  }
}

TEST_CASE("dataset: two builds of one log are byte-identical", "[dataset]") {
  const fs::path a = kLogs + "/collect_a", b = kLogs + "/collect_b";
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    INFO(rel.string());
    REQUIRE(fs::exists(b / rel));
    CHECK(slurp(e.path()) == slurp(b / rel));
    ++files;
  }
  CHECK(files == 1 + schema().size());
}

TEST_CASE("dataset: pose track and labels agree with the simulator's truth", "[dataset]") {
  const DatasetConfig c = sim_config();
  const TruthReport r = check_against_truth(kLogs + "/collect_a", kLogs + "/collect_truth.lcmlog",
                                            c.horizon_s, c.label_window_s);
  INFO(r.describe());
  // Compared: samples the truth calls on all four wheels (in this world two wheels leave the
  // rocks now and then for up to 0.4 s: about a third of the 30 s log's windows hold such a tick).
  REQUIRE(r.compared >= 150);
  // The wheels-off flag is rarely raised where no wheel left the ground.
  CHECK(r.airborne.flagged_false * 10 <= r.airborne.flagged);
  // The pose track: the receiver's positions (RTK fixed: 1.5 cm; float: decimetres, which the
  // track cannot beat), the heading corrected only where the wheels roll without sliding.
  CHECK(r.position_m.mae < 0.15);
  REQUIRE(r.position_rtk_fixed_m.n >= 30);
  CHECK(r.position_rtk_fixed_m.mae < 0.03);
  CHECK(r.position_rtk_fixed_m.max_abs < 0.06);
  CHECK(r.heading_rad.mae < 0.01);
  CHECK(r.heading_rad.max_abs < 0.03);
  CHECK(r.speed_forward_mps.mae < 0.05);
  CHECK(r.speed_left_mps.mae < 0.05);
  // Sliding: the lateral ground velocity of the rear axle (the truth's own definition).
  CHECK(r.sliding_mps.mae < 0.05);
  CHECK(r.sliding_mps.max_abs < 0.25);
  CHECK(r.sliding_mps.correlation > 0.98);
  // Roll and bumpiness are the truth's statistic on the recorded IMU: they follow the truth,
  // above it by at most the sensor's noise floor. Zero-mean noise only adds to a mean absolute
  // rate (E|x + n| >= |x|): the whole floor where the truth is near zero, less where the truth's
  // rates are large against the noise (this world's rough ground).
  const double roll_floor = noise_floor(0.0035), bump_floor = noise_floor(0.025);
  CHECK(r.roll_radps2.correlation > 0.85);
  CHECK(r.roll_radps2.bias > 0.0);
  CHECK(r.roll_radps2.bias < 1.2 * roll_floor);
  CHECK(r.roll_radps2.mae < 1.2 * roll_floor);
  CHECK(r.bumpiness_mps3.correlation > 0.75);
  CHECK(r.bumpiness_mps3.bias > 0.0);
  CHECK(r.bumpiness_mps3.bias < 1.2 * bump_floor);
  CHECK(r.bumpiness_mps3.mae < 1.2 * bump_floor);
}

TEST_CASE("dataset: views are distinct past frames above the visibility threshold", "[dataset]") {
  const std::string dir = kLogs + "/collect_a";
  const DatasetConfig c = sim_config();
  const auto count = concat<std::uint8_t>(dir, "view_count");
  const auto vis = concat<float>(dir, "view_visible");
  const auto age = concat<float>(dir, "view_age_s");
  const auto seq = concat<std::int64_t>(dir, "view_frame_seq");
  const auto flags = concat<std::uint32_t>(dir, "flags");
  const auto patches = concat<std::uint8_t>(dir, "patches");
  const std::size_t n = count.size();
  const std::size_t plane = cahsor::features::kPatchFloats;
  std::size_t two = 0;
  double ncc_same = 0, ncc_other = 0;
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int k = count[i];
    CHECK((k >= c.min_views) == ((flags[i] & flag::kFewViews) == 0));
    two += k >= 2;
    for (int v = 0; v < 3; ++v) {
      const std::size_t j = i * 3 + static_cast<std::size_t>(v);
      if (v < k) {
        CHECK(static_cast<double>(vis[j]) >= c.min_visible);
        CHECK(age[j] >= 0.0f);  // a frame taken at or before the sample time
        CHECK(static_cast<double>(age[j]) <= c.view_history_s + 1e-6);
        for (int u = 0; u < v; ++u)
          CHECK(seq[j] != seq[i * 3 + static_cast<std::size_t>(u)]);  // different frames
      } else {
        CHECK(seq[j] == -1);
        CHECK(vis[j] == 0.0f);
      }
    }
    // The same ground from two frames looks alike: normalised cross-correlation of the two
    // views' green planes (8 x 8 blocks: the far view is blurred), against a sample 5 s away.
    const std::size_t o = (i + 50) % n;
    if (k >= 2 && count[o] >= 1) {
      auto blocks = [&](std::size_t s, int v) {
        std::vector<double> b(64, 0.0);
        const std::uint8_t* g =
            patches.data() + (s * 3 + static_cast<std::size_t>(v)) * plane + 64 * 64;
        for (int y = 0; y < 64; ++y)
          for (int x = 0; x < 64; ++x)
            b[static_cast<std::size_t>((y / 8) * 8 + x / 8)] += g[y * 64 + x];
        return b;
      };
      auto ncc = [](const std::vector<double>& a, const std::vector<double>& b) {
        double ma = 0, mb = 0;
        for (std::size_t q = 0; q < a.size(); ++q) {
          ma += a[q];
          mb += b[q];
        }
        ma /= a.size();
        mb /= b.size();
        double ab = 0, aa = 0, bb = 0;
        for (std::size_t q = 0; q < a.size(); ++q) {
          ab += (a[q] - ma) * (b[q] - mb);
          aa += (a[q] - ma) * (a[q] - ma);
          bb += (b[q] - mb) * (b[q] - mb);
        }
        return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : 0.0;
      };
      ncc_same += ncc(blocks(i, 0), blocks(i, 1));
      ncc_other += ncc(blocks(i, 0), blocks(o, 0));
      ++pairs;
    }
  }
  INFO("samples " << n << ", with two views " << two << ", NCC same ground " << ncc_same / pairs
                  << ", other ground " << ncc_other / pairs);
  CHECK(two >= n * 8 / 10);
  REQUIRE(pairs > 100);
  CHECK(ncc_same / pairs > 0.5);
  CHECK(ncc_same / pairs > ncc_other / pairs + 0.3);
}

namespace {

// The simulator's truth of a log, for the checks only.
struct Truth {
  double t, x, y, tilt_cos;
  int wheels;
  bool reset;
};

std::vector<Truth> read_truth(const std::string& path) {
  std::vector<Truth> truth;
  LogFile log(path);
  LogEvent ev;
  while (log.parser().next(ev)) {
    if (ev.channel != "CAHSOR_SIM_TRUTH") continue;
    cahsor::sim_truth_t m;
    REQUIRE(m.decode(ev.data.data(), 0, static_cast<int>(ev.data.size())) ==
            static_cast<int>(ev.data.size()));
    truth.push_back({static_cast<double>(m.t_ns) * 1e-9, m.pos_enu_m[0], m.pos_enu_m[1],
                     std::cos(m.rpy_rad[0]) * std::cos(m.rpy_rad[1]), m.wheels_on_ground,
                     m.reset != 0});
  }
  return truth;
}

template <typename Pred>
bool any(const std::vector<Truth>& truth, double t0, double t1, Pred pred) {
  for (const Truth& s : truth)
    if (s.t >= t0 && s.t <= t1 && pred(s)) return true;
  return false;
}

// Some run of ticks in [t0, t1] on which pred holds for at least min_s.
template <typename Pred>
bool held(const std::vector<Truth>& truth, double t0, double t1, double min_s, Pred pred) {
  double since = -1;
  for (const Truth& s : truth) {
    if (s.t < t0 || s.t > t1 || !pred(s)) {
      since = -1;
      continue;
    }
    if (since < 0) since = s.t;
    if (s.t - since >= min_s - 1e-9) return true;
  }
  return false;
}

const Truth& truth_at(const std::vector<Truth>& truth, double t) {
  return *std::min_element(truth.begin(), truth.end(), [&](const Truth& a, const Truth& b) {
    return std::abs(a.t - t) < std::abs(b.t - t);
  });
}

}  // namespace

TEST_CASE("dataset: rollover and wheels off the ground are flagged, nothing dropped", "[dataset]") {
  const std::string dir = kLogs + "/maneuver";
  const DatasetConfig c = sim_config();
  const auto t = concat<double>(dir, "time_s");
  const auto flags = concat<std::uint32_t>(dir, "flags");
  // Every sample time of the run is there, flagged or not: 8 s less the IMU window and Δ.
  REQUIRE(t.size() >= 50);
  for (std::size_t i = 1; i < t.size(); ++i)
    CHECK(t[i] - t[i - 1] == Approx(0.1).margin(0.021));
  const std::vector<Truth> truth = read_truth(kLogs + "/maneuver_truth.lcmlog");
  const double window = c.imu_window / c.recording.imu_rate_hz;
  std::size_t rolled = 0, lifted = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double tau = t[i] + c.horizon_s;
    INFO("sample at " << t[i] << " flags " << flags[i]);
    // Rolled over (tilted past 45 degrees, or put back) in the sample's window: flagged; and a
    // sample flagged for it is within the settle time of such a state.
    const auto over = [](const Truth& s) { return s.tilt_cos < std::cos(0.785) || s.reset; };
    const bool truth_rolled = any(truth, t[i] - window, tau, over);
    const bool near_roll = any(truth, t[i] - window - c.upright_settle_s - 0.05, tau, over);
    const bool f_roll = (flags[i] & flag::kRollover) != 0;
    if (truth_rolled) CHECK(f_roll);
    if (f_roll) CHECK(near_roll);
    rolled += f_roll;
    // Two or more wheels off the ground between t and t + Δ for at least lift_min_s before the
    // rollover (the inside wheels lifting in the full-lock turn): flagged. A flag is never
    // without a wheel off. (Two wheels hopping for a few milliseconds is the ground's roughness;
    // the builder leaves it to the bumpiness label.)
    const bool f_lift = (flags[i] & flag::kAirborne) != 0;
    const auto off = [](const Truth& s) { return s.wheels <= 2; };
    if (held(truth, t[i], tau, c.lift_min_s, off) && !truth_rolled) CHECK(f_lift);
    if (f_lift)
      CHECK(any(truth, t[i] - 0.05, tau + 0.05, [](const Truth& s) { return s.wheels < 4; }));
    lifted += f_lift;
  }
  CHECK(rolled >= 10);
  CHECK(lifted >= 5);
}

// views.level (what cahsord cuts with its IMU lost, for tools/train/compare_level_cut.py): the same
// samples, only the views differ (which frames qualify, hence few_views, and the pixels), and a
// view of the same frame differs wherever the vehicle was tilted.
TEST_CASE("dataset: views.level cuts the same samples' views at the body level", "[dataset]") {
  const std::string imu = kLogs + "/maneuver", level = kLogs + "/maneuver_level";
  auto level_of = [](const std::string& dir) {
    const JsonValue m = manifest(dir);
    return m.find("config")->find("views")->find("level")->boolean();
  };
  CHECK(level_of(level));
  CHECK_FALSE(level_of(imu));
  CHECK(concat<double>(imu, "time_s") == concat<double>(level, "time_s"));
  for (const char* a : {"labels", "command", "velocity", "accel"})
    CHECK(concat<float>(imu, a) == concat<float>(level, a));
  auto flags = [](const std::string& dir) {
    auto f = concat<std::uint32_t>(dir, "flags");
    for (auto& x : f)
      x &= ~flag::kFewViews;
    return f;
  };
  CHECK(flags(imu) == flags(level));
  const auto pose = concat<double>(imu, "pose");  // [N][2][5]: x, y, yaw, roll, pitch at t, t + Δ
  const auto count = concat<std::uint8_t>(imu, "view_count");
  const auto count_l = concat<std::uint8_t>(level, "view_count");
  const auto seq = concat<std::int64_t>(imu, "view_frame_seq");
  const auto seq_l = concat<std::int64_t>(level, "view_frame_seq");
  const auto p = concat<std::uint8_t>(imu, "patches");
  const auto pl = concat<std::uint8_t>(level, "patches");
  const std::size_t view = cahsor::features::kPatchFloats;  // one view, 3 planes
  std::size_t pairs = 0, differ = 0;
  for (std::size_t i = 0; i < count.size(); ++i) {
    // Tilted by 2 degrees or more at t (the views are at most a second or two older, while the
    // full-lock turn leans the vehicle over before it lifts its wheels).
    const double tilt = std::max(std::fabs(pose[i * 10 + 3]), std::fabs(pose[i * 10 + 4]));
    if (tilt < 0.035) continue;
    for (std::size_t v = 0; v < 3; ++v) {
      const std::size_t j = i * 3 + v;
      if (v >= count[i] || seq[j] < 0) continue;
      for (std::size_t u = 0; u < count_l[i]; ++u) {
        if (seq_l[i * 3 + u] != seq[j]) continue;
        ++pairs;
        const auto a = p.begin() + static_cast<std::ptrdiff_t>(j * view);
        differ += !std::equal(a, a + static_cast<std::ptrdiff_t>(view),
                              pl.begin() + static_cast<std::ptrdiff_t>((i * 3 + u) * view));
      }
    }
  }
  CHECK(pairs >= 4);
  CHECK(differ == pairs);
}

TEST_CASE("dataset: footprints on held-out ground are flagged, nothing dropped", "[dataset]") {
  const std::string dir = kLogs + "/straight";
  const DatasetConfig c = sim_config();
  const auto t = concat<double>(dir, "time_s");
  const auto flags = concat<std::uint32_t>(dir, "flags");
  REQUIRE(t.size() >= 80);  // 11 s less the IMU window and Δ
  for (std::size_t i = 1; i < t.size(); ++i)
    CHECK(t[i] - t[i - 1] == Approx(0.1).margin(0.021));
  const std::vector<Truth> truth = read_truth(kLogs + "/straight_truth.lcmlog");
  std::size_t held_out = 0, kept = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    INFO("sample at " << t[i] << " flags " << flags[i]);
    // Held out: the footprint centre at t + Δ (the chassis origin the truth reports) in the
    // grass cell declared held out (x 16..32, y 0..16 in the simulator's frame).
    const Truth& s = truth_at(truth, t[i] + c.horizon_s);
    const bool inside = s.x > 16.0 && s.x < 32.0 && s.y > 0.0 && s.y < 16.0;
    const bool edge = std::abs(s.x - 16.0) < 0.1 || std::abs(s.x - 32.0) < 0.1;
    const bool f_held = (flags[i] & flag::kHeldOut) != 0;
    if (!edge && (flags[i] & flag::kPoseInvalid) == 0) CHECK(f_held == inside);
    held_out += f_held;
    kept += !f_held;
  }
  CHECK(held_out >= 20);
  CHECK(kept >= 20);
}

namespace {

// The collect log with bytes [cut, end) removed, or one byte changed.
std::string damaged_copy(const std::string& name, std::uint64_t cut, std::int64_t flip) {
  std::string b = slurp(kLogs + "/collect.lcmlog");
  if (flip >= 0)
    b[static_cast<std::size_t>(flip)] = static_cast<char>(b[static_cast<std::size_t>(flip)] ^ 0x5A);
  if (cut < b.size()) b.resize(cut);
  const std::string p = kLogs + "/" + name;
  std::ofstream(p, std::ios::binary) << b;
  return p;
}

// Offsets of the events of a log (its own parser, on the whole log).
std::vector<std::pair<std::uint64_t, std::string>> events(const std::string& path) {
  LogFile log(path);
  std::vector<std::pair<std::uint64_t, std::string>> out;
  LogEvent ev;
  while (log.parser().next(ev))
    out.emplace_back(ev.offset, std::string(ev.channel));
  return out;
}

BuildResult build(const std::string& log, const std::string& out) {
  fs::remove_all(out);
  BuildOptions o;
  o.logs = {log};
  o.out_dir = out;
  return build_dataset(sim_config(), o);
}

}  // namespace

TEST_CASE("dataset: a truncated log names the file and offset and keeps the samples before",
          "[dataset]") {
  const auto ev = events(kLogs + "/collect.lcmlog");
  // Cut inside an event about 60 % into the log.
  const auto& last = ev[ev.size() * 6 / 10];
  const std::string log = damaged_copy("truncated.lcmlog", last.first + 20, -1);
  const BuildResult r = build(log, kLogs + "/truncated");
  REQUIRE(r.damaged());
  REQUIRE(r.logs[0].errors.size() == 1);
  const LogError& e = r.logs[0].errors[0];
  CHECK(e.offset == last.first);
  CHECK(e.describe().find("truncated.lcmlog: byte " + std::to_string(last.first)) !=
        std::string::npos);
  CHECK(e.what.find("truncated") != std::string::npos);
  // The samples before the cut are there, the same samples as from the whole log: same times,
  // the same IMU-made labels.
  const auto full_t = concat<double>(kLogs + "/collect_a", "time_s");
  const auto cut_t = concat<double>(kLogs + "/truncated", "time_s");
  const auto full_l = concat<float>(kLogs + "/collect_a", "labels");
  const auto cut_l = concat<float>(kLogs + "/truncated", "labels");
  CHECK(cut_t.size() >= full_t.size() / 2);
  REQUIRE(cut_t.size() < full_t.size());
  for (std::size_t i = 0; i < cut_t.size(); ++i) {
    CHECK(cut_t[i] == full_t[i]);
    CHECK(cut_l[i * 3 + 1] == full_l[i * 3 + 1]);
    CHECK(cut_l[i * 3 + 2] == full_l[i * 3 + 2]);
  }
  const JsonValue m = manifest(kLogs + "/truncated");
  const JsonValue& l = m.find("logs")->items()[0];
  CHECK(l.find("damaged")->boolean());
  CHECK(l.find("errors")->items()[0].find("offset")->number() == static_cast<double>(last.first));
}

TEST_CASE("dataset: a corrupted record is named and costs nothing else", "[dataset]") {
  const auto ev = events(kLogs + "/collect.lcmlog");
  // The sync word of an event a third into the log, and the fingerprint of a camera frame
  // (an image_t that no longer decodes) two thirds in.
  const auto& a = ev[ev.size() / 3];
  std::size_t k = ev.size() * 2 / 3;
  while (ev[k].second != "CAHSOR_CAMERA")
    ++k;
  const auto& b = ev[k];
  std::string bytes = slurp(kLogs + "/collect.lcmlog");
  bytes[a.first] = static_cast<char>(bytes[a.first] ^ 0xFF);
  bytes[b.first + kLcmEventHeader + b.second.size() + 2] ^= 0x5A;
  const std::string log = kLogs + "/corrupted.lcmlog";
  std::ofstream(log, std::ios::binary) << bytes;
  const BuildResult r = build(log, kLogs + "/corrupted");
  REQUIRE(r.damaged());
  const auto& errs = r.logs[0].errors;
  REQUIRE(errs.size() == 2);
  CHECK(errs[0].offset == a.first);
  CHECK(errs[0].file == log);
  CHECK(errs[0].describe() == log + ": byte " + std::to_string(a.first) + ": " + errs[0].what);
  CHECK(errs[1].offset == b.first);
  CHECK(errs[1].what.find("CAHSOR_CAMERA: not a valid image_t") != std::string::npos);
  // Every sample time of the whole log is there.
  const auto full_t = concat<double>(kLogs + "/collect_a", "time_s");
  const auto bad_t = concat<double>(kLogs + "/corrupted", "time_s");
  CHECK(bad_t == full_t);
}
