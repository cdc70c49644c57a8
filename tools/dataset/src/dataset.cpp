#include "cahsor/dataset/dataset.hpp"

#include <sodium.h>

#include <charconv>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "cahsor/dataset/npy.hpp"
#include "cahsor/features/patch.hpp"

namespace cahsor::dataset {

namespace fs = std::filesystem;

namespace {

// A small JSON writer: objects and arrays with 2-space indentation, shortest round-trip numbers.
class Json {
 public:
  std::string str() const { return out_; }
  Json& open(char c) {
    comma();
    out_ += c;
    first_.push_back(true);
    return *this;
  }
  Json& close(char c) {
    const bool empty = first_.back();
    first_.pop_back();
    if (!empty) newline();
    out_ += c;
    return *this;
  }
  Json& key(const std::string& k) {
    comma();
    string(k);
    out_ += ": ";
    pending_key_ = true;
    return *this;
  }
  Json& value(const std::string& s) {
    comma();
    string(s);
    return *this;
  }
  Json& value(const char* s) { return value(std::string(s)); }
  Json& value(double v) {
    comma();
    number(v);
    return *this;
  }
  Json& value(std::uint64_t v) {
    comma();
    out_ += std::to_string(v);
    return *this;
  }
  Json& value(std::int64_t v) {
    comma();
    out_ += std::to_string(v);
    return *this;
  }
  Json& value(int v) { return value(static_cast<std::int64_t>(v)); }
  Json& value(bool v) {
    comma();
    out_ += v ? "true" : "false";
    return *this;
  }
  Json& null() {
    comma();
    out_ += "null";
    return *this;
  }
  template <typename T>
  Json& kv(const std::string& k, const T& v) {
    key(k);
    return value(v);
  }
  // A list of numbers, on one line: as the value of key k, or as an element of an array.
  template <typename T>
  Json& list(const std::string& k, const T& v) {
    key(k);
    return inline_list(v);
  }
  template <typename T>
  Json& inline_list(const T& v) {
    comma();
    out_ += '[';
    bool first = true;
    for (const auto& x : v) {
      if (!first) out_ += ", ";
      first = false;
      number(x);
    }
    out_ += ']';
    return *this;
  }

 private:
  template <typename T>
  void number(T v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
    out_.append(buf, r.ptr);
  }
  void newline() {
    out_ += '\n';
    out_.append(2 * first_.size(), ' ');
  }
  void comma() {
    if (pending_key_) {
      pending_key_ = false;
      return;
    }
    if (first_.empty()) return;
    if (!first_.back()) out_ += ',';
    first_.back() = false;
    newline();
  }
  void string(const std::string& s) {
    out_ += '"';
    for (const unsigned char c : s) {
      if (c == '"' || c == '\\') {
        out_ += '\\';
        out_ += static_cast<char>(c);
      } else if (c < 0x20) {
        char b[8];
        std::snprintf(b, sizeof b, "\\u%04x", c);
        out_ += b;
      } else {
        out_ += static_cast<char>(c);
      }
    }
    out_ += '"';
  }
  std::string out_;
  std::vector<bool> first_;
  bool pending_key_ = false;
};

struct ArraySpec {
  const char* name;
  const char* descr;
  std::size_t item;
};

// One shard's arrays in memory, written when full.
class ShardBuffer {
 public:
  explicit ShardBuffer(const DatasetConfig& c)
      : views_(static_cast<std::size_t>(c.max_views)),
        window_(static_cast<std::size_t>(c.imu_window)) {}
  void add(const Sample& s) {
    append(patches_, s.patches.data(), s.patches.size());
    append(view_count_, static_cast<std::uint8_t>(s.views));
    append(view_visible_, s.view_visible.data(), views_);
    append(view_age_, s.view_age_s.data(), views_);
    append(view_seq_, s.view_seq.data(), views_);
    append(accel_, s.accel.data(), window_ * 3);
    append(gyro_, s.gyro.data(), window_ * 3);
    append(velocity_, s.velocity.data(), 2);
    append(command_, s.command.data(), 8);
    append(labels_, s.labels.data(), 3);
    append(flags_, s.flags);
    append(time_, s.t);
    append(index_, s.index);
    append(pose_, s.pose_t.data(), 5);
    append(pose_, s.pose_label.data(), 5);
    ++n_;
  }
  std::size_t size() const { return n_; }
  void clear() {
    for (auto* b : {&patches_, &view_count_, &view_visible_, &view_age_, &view_seq_, &accel_,
                    &gyro_, &velocity_, &command_, &labels_, &flags_, &time_, &index_, &pose_})
      b->clear();
    n_ = 0;
  }
  // (name, descr, per-sample shape, bytes)
  struct Out {
    std::string name, descr;
    std::vector<std::uint64_t> shape;
    const std::vector<std::uint8_t>* bytes;
  };
  std::vector<Out> arrays() const {
    const std::uint64_t n = n_, v = views_, w = window_;
    const std::uint64_t side = features::kPatchSide;
    return {{"patches", "|u1", {n, v, 3, side, side}, &patches_},
            {"view_count", "|u1", {n}, &view_count_},
            {"view_visible", "<f4", {n, v}, &view_visible_},
            {"view_age_s", "<f4", {n, v}, &view_age_},
            {"view_frame_seq", "<i8", {n, v}, &view_seq_},
            {"accel", "<f4", {n, w, 3}, &accel_},
            {"gyro", "<f4", {n, w, 3}, &gyro_},
            {"velocity", "<f4", {n, 2}, &velocity_},
            {"command", "<f4", {n, 8}, &command_},
            {"labels", "<f4", {n, 3}, &labels_},
            {"flags", "<u4", {n}, &flags_},
            {"time_s", "<f8", {n}, &time_},
            {"sample_index", "<i8", {n}, &index_},
            {"pose", "<f8", {n, 2, 5}, &pose_}};
  }

 private:
  template <typename T>
  static void append(std::vector<std::uint8_t>& b, const T* p, std::size_t count) {
    const auto* c = reinterpret_cast<const std::uint8_t*>(p);
    b.insert(b.end(), c, c + count * sizeof(T));  // little-endian host (x86-64, aarch64)
  }
  template <typename T>
  static void append(std::vector<std::uint8_t>& b, T v) {
    append(b, &v, 1);
  }
  std::size_t views_, window_, n_ = 0;
  std::vector<std::uint8_t> patches_, view_count_, view_visible_, view_age_, view_seq_, accel_,
      gyro_, velocity_, command_, labels_, flags_, time_, index_, pose_;
};

struct FileEntry {
  std::string name, sha256, descr;
  std::vector<std::uint64_t> shape;
  std::uint64_t bytes = 0;
};
struct ShardEntry {
  std::string dir;
  std::size_t log = 0;
  std::uint64_t samples = 0, first_sample = 0;
  std::vector<FileEntry> files;
};

std::string write_file(const fs::path& p, const std::string& header,
                       const std::vector<std::uint8_t>& data) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  f.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
  f.close();
  if (!f) throw std::runtime_error(p.string() + ": cannot write");
  crypto_hash_sha256_state st;
  crypto_hash_sha256_init(&st);
  crypto_hash_sha256_update(&st, reinterpret_cast<const unsigned char*>(header.data()),
                            header.size());
  crypto_hash_sha256_update(&st, data.data(), data.size());
  unsigned char h[crypto_hash_sha256_BYTES];
  crypto_hash_sha256_final(&st, h);
  char hex[2 * crypto_hash_sha256_BYTES + 1];
  sodium_bin2hex(hex, sizeof hex, h, sizeof h);
  return hex;
}

ShardEntry flush(const ShardBuffer& b, const fs::path& out, std::size_t shard, std::size_t log,
                 std::uint64_t first) {
  char name[32];
  std::snprintf(name, sizeof name, "shard-%05zu", shard);
  ShardEntry e;
  e.dir = name;
  e.log = log;
  e.samples = b.size();
  e.first_sample = first;
  fs::create_directories(out / name);
  for (const auto& a : b.arrays()) {
    FileEntry f;
    f.name = a.name + ".npy";
    f.descr = a.descr;
    f.shape = a.shape;
    const std::string header = npy_header(a.descr, a.shape);
    f.sha256 = write_file(out / name / f.name, header, *a.bytes);
    f.bytes = header.size() + a.bytes->size();
    e.files.push_back(std::move(f));
  }
  return e;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void config_json(Json& j, const DatasetConfig& c) {
  j.key("config").open('{');
  j.kv("vehicle_config", fs::path(c.vehicle_config).filename().string());
  const auto& k = c.calibration;
  j.key("camera_calibration").open('{');
  j.list("image_size", std::vector<int>{k.intrinsics.width, k.intrinsics.height});
  j.list("fx_fy_cx_cy",
         std::vector<double>{k.intrinsics.fx, k.intrinsics.fy, k.intrinsics.cx, k.intrinsics.cy});
  j.list("distortion_k1_k2_p1_p2_k3",
         std::vector<double>(k.distortion.coeffs.begin(), k.distortion.coeffs.end()));
  j.list("t_vc_m", std::vector<double>(k.extrinsics.t_vc_m.begin(), k.extrinsics.t_vc_m.end()));
  j.list("q_vc_wxyz",
         std::vector<double>(k.extrinsics.q_vc_wxyz.begin(), k.extrinsics.q_vc_wxyz.end()));
  j.close('}');
  j.list("patch_length_width_m", std::vector<double>{c.patch_length_m, c.patch_width_m});
  j.key("sampling").open('{');
  j.kv("rate_hz", c.sample_rate_hz).kv("horizon_s", c.horizon_s);
  j.kv("label_window_s", c.label_window_s).kv("footprint_centre_x_m", c.footprint_centre_x_m);
  j.kv("imu_window", c.imu_window).kv("command_period_s", c.command_period_s);
  j.close('}');
  j.key("views").open('{');
  j.kv("max", c.max_views).kv("min", c.min_views).kv("min_visible", c.min_visible);
  j.kv("history_s", c.view_history_s).kv("max_distance_m", c.max_view_distance_m);
  j.kv("level", c.level_views);
  j.close('}');
  j.key("flags").open('{');
  j.kv("rollover_tilt_deg", c.rollover_tilt_deg).kv("upright_settle_s", c.upright_settle_s);
  j.kv("lift_tilt_deg", c.lift_tilt_deg).kv("lift_lateral_g", c.lift_lateral_g);
  j.kv("lift_min_s", c.lift_min_s).kv("freefall_g", c.freefall_g);
  j.kv("freefall_min_s", c.freefall_min_s).kv("held_out_log", c.held_out_log);
  j.key("held_out_regions").open('[');
  for (const auto& r : c.held_out_regions) {
    j.open('{').kv("name", r.name).key("polygon_lat_lon_deg").open('[');
    for (const auto& v : r.lat_lon_deg)
      j.inline_list(v);
    j.close(']').close('}');
  }
  j.close(']');
  j.close('}');
  const auto& r = c.recording;
  j.key("sensors").open('{');
  j.kv("imu_rate_hz", r.imu_rate_hz).kv("gps_latency_s", r.gps_latency_s);
  j.kv("camera_latency_s", r.camera_latency_s);
  j.list("gps_antenna_m",
         std::vector<double>(c.pose.gps_antenna_m.begin(), c.pose.gps_antenna_m.end()));
  j.list("imu_position_m",
         std::vector<double>(c.pose.imu_position_m.begin(), c.pose.imu_position_m.end()));
  j.list("imu_mounting_rpy_rad",
         std::vector<double>{r.imu_mounting.roll_rad, r.imu_mounting.pitch_rad,
                             r.imu_mounting.yaw_rad});
  if (r.origin)
    j.list("enu_origin",
           std::vector<double>{r.origin->lat_deg, r.origin->lon_deg, r.origin->height_m});
  else
    j.key("enu_origin").null();
  j.close('}');
  j.key("vehicle").open('{');
  j.kv("wheelbase_m", c.pose.wheelbase_m).kv("track_m", c.pose.track_m);
  j.close('}');
  j.kv("shard_samples", c.shard_samples);
  j.close('}');
}

void errors_json(Json& j, const std::string& k, const std::vector<LogError>& v) {
  j.key(k).open('[');
  for (const auto& e : v)
    j.open('{').kv("offset", e.offset).kv("what", e.what).close('}');
  j.close(']');
}

}  // namespace

bool BuildResult::damaged() const {
  for (const auto& l : logs)
    if (!l.errors.empty()) return true;
  return false;
}

std::string sha256_hex(const std::uint8_t* data, std::size_t size) {
  unsigned char h[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(h, data, size);
  char hex[2 * crypto_hash_sha256_BYTES + 1];
  sodium_bin2hex(hex, sizeof hex, h, sizeof h);
  return hex;
}

const std::vector<std::string>& shard_arrays() {
  static const std::vector<std::string> k = {
      "patches", "view_count", "view_visible", "view_age_s", "view_frame_seq",
      "accel",   "gyro",       "velocity",     "command",    "labels",
      "flags",   "time_s",     "sample_index", "pose"};
  return k;
}

BuildResult build_dataset(const DatasetConfig& cfg, const BuildOptions& o) {
  if (sodium_init() < 0) throw std::runtime_error("libsodium failed to initialise");
  const fs::path out(o.out_dir);
  if (fs::exists(out) && (!fs::is_directory(out) || !fs::is_empty(out)))
    throw std::runtime_error(o.out_dir + ": exists and is not an empty directory");
  fs::create_directories(out);
  BuildResult res;
  std::vector<ShardEntry> shards;
  ShardBuffer buf(cfg);
  auto progress = [&](const std::string& s, std::uint64_t d, std::uint64_t t) {
    if (o.progress) o.progress(s, d, t);
  };
  for (std::size_t li = 0; li < o.logs.size(); ++li) {
    const std::string& path = o.logs[li];
    LogReport rep;
    rep.file = fs::path(path).filename().string();
    auto t0 = std::chrono::steady_clock::now();
    LogFile log(path);
    LogParser& p = log.parser();
    rep.bytes = p.size();
    progress("read " + rep.file, 0, p.size());
    Recording rec = read_recording(
        p, cfg.recording, [&](std::uint64_t at) { progress("read " + rep.file, at, p.size()); });
    progress("read " + rep.file, p.size(), p.size());
    rep.errors = rec.errors;
    rep.warnings = rec.warnings;
    rep.seconds_read = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    const PoseTrack track = PoseTrack::estimate(rec, cfg.pose);
    rep.pose = track.stats();
    rep.seconds_pose = seconds_since(t0);
    rep.span_s = rec.imu.empty() ? 0.0 : rec.imu.back().t - rec.imu.front().t;
    if (rec.frame) rep.enu_origin = rec.frame->origin();
    t0 = std::chrono::steady_clock::now();
    SampleBuilder sb(rec, track, p, cfg);
    const std::size_t n = sb.times().size();
    Sample s;
    std::uint64_t first = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sb.build(i, s);
      buf.add(s);
      if (buf.size() == static_cast<std::size_t>(cfg.shard_samples)) {
        shards.push_back(flush(buf, out, shards.size(), li, first));
        first += buf.size();
        buf.clear();
      }
      if (i % 64 == 0) progress("samples " + rep.file, i, n);
    }
    if (buf.size() > 0) {
      shards.push_back(flush(buf, out, shards.size(), li, first));
      buf.clear();
    }
    progress("samples " + rep.file, n, n);
    rep.samples = n;
    rep.sample_stats = sb.stats();
    rep.seconds_samples = seconds_since(t0);
    // The hash of what was read: the provenance of every weight file trained on it.
    rep.sha256 = sha256_hex(p.bytes().data(), p.bytes().size());
    res.samples += n;
    res.logs.push_back(std::move(rep));
  }
  res.shards = shards.size();
  // ---- manifest
  Json j;
  j.open('{');
  j.kv("format", "cahsor-dataset").kv("format_version", kFormatVersion);
  j.kv("generator", o.generator);
  config_json(j, cfg);
  j.key("flag_bits").open('{');
  for (int b = 0; b < flag::kCount; ++b)
    j.kv(flag::name(b), b);
  j.close('}');
  j.kv("samples", res.samples);
  j.key("logs").open('[');
  for (const auto& l : res.logs) {
    j.open('{');
    j.kv("file", l.file).kv("bytes", l.bytes).kv("sha256", l.sha256);
    j.kv("damaged", !l.errors.empty());
    errors_json(j, "errors", l.errors);
    errors_json(j, "warnings", l.warnings);
    j.kv("span_s", l.span_s).kv("samples", l.samples);
    if (l.enu_origin)
      j.list("enu_origin", std::vector<double>{l.enu_origin->lat_deg, l.enu_origin->lon_deg,
                                               l.enu_origin->height_m});
    else
      j.key("enu_origin").null();
    j.key("flag_counts").open('{');
    for (int b = 0; b < flag::kCount; ++b)
      j.kv(flag::name(b), l.sample_stats.flag_counts[static_cast<std::size_t>(b)]);
    j.close('}');
    j.list("view_count_histogram", l.sample_stats.view_histogram);
    j.kv("frames_decoded", l.sample_stats.frames_decoded);
    j.kv("frame_errors", l.sample_stats.frame_errors);
    const PoseStats& ps = l.pose;
    j.key("pose").open('{');
    j.kv("segments", static_cast<std::uint64_t>(ps.segments));
    j.kv("course_over_ground_updates", static_cast<std::uint64_t>(ps.cog_updates));
    j.kv("course_over_ground_rejected", static_cast<std::uint64_t>(ps.cog_rejected_slip));
    j.kv("zero_rate_updates", static_cast<std::uint64_t>(ps.zero_rate_updates));
    j.kv("gps_position_updates", static_cast<std::uint64_t>(ps.gps_position_updates));
    j.kv("gps_velocity_updates", static_cast<std::uint64_t>(ps.gps_velocity_updates));
    j.kv("wheel_updates", static_cast<std::uint64_t>(ps.wheel_updates));
    j.kv("heading_resets", static_cast<std::uint64_t>(ps.heading_resets));
    j.kv("gyro_bias_radps", ps.gyro_bias_radps);
    j.close('}');
    j.close('}');
  }
  j.close(']');
  j.key("shards").open('[');
  for (const auto& s : shards) {
    j.open('{').kv("dir", s.dir).kv("log", static_cast<std::uint64_t>(s.log));
    j.kv("samples", s.samples).kv("first_sample", s.first_sample);
    j.key("files").open('{');
    for (const auto& f : s.files) {
      j.key(f.name).open('{').kv("dtype", f.descr).list("shape", f.shape);
      j.kv("bytes", f.bytes).kv("sha256", f.sha256).close('}');
    }
    j.close('}').close('}');
  }
  j.close(']');
  j.close('}');
  const std::string text = j.str() + "\n";
  {
    std::ofstream f(out / "manifest.json", std::ios::binary | std::ios::trunc);
    f << text;
    f.close();
    if (!f) throw std::runtime_error((out / "manifest.json").string() + ": cannot write");
  }
  res.manifest_sha256 = sha256_hex(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  return res;
}

}  // namespace cahsor::dataset
