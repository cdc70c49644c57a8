#pragma once
// Logs -> shards + manifest (tools/dataset/README.md is the format). Deterministic: the same
// logs, configuration and builder give byte-identical files (no times of day, no host paths).
// A damaged log is built as far as it is readable: its errors (file and byte offset) are in the
// manifest and in the result, and every sample before and after the damage is kept.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cahsor/dataset/config.hpp"
#include "cahsor/dataset/lcm_log.hpp"
#include "cahsor/dataset/pose_track.hpp"
#include "cahsor/dataset/samples.hpp"

namespace cahsor::dataset {

inline constexpr int kFormatVersion = 1;

// Progress of a long stage: called with (stage name, done, total); total 0 = unknown.
using ProgressFn =
    std::function<void(const std::string& stage, std::uint64_t done, std::uint64_t total)>;

struct BuildOptions {
  std::vector<std::string> logs;
  std::string out_dir;  // created; must not exist or be empty
  std::string generator = "cahsor-dataset";
  ProgressFn progress;  // optional
};

struct LogReport {
  std::string file;  // the log's file name (no directory: the manifest names no host path)
  std::uint64_t bytes = 0;
  std::string sha256;
  std::vector<LogError> errors, warnings;
  std::uint64_t samples = 0;
  PoseStats pose;
  SampleStats sample_stats;
  double seconds_read = 0, seconds_pose = 0, seconds_samples = 0;
  double span_s = 0;                                // recorded time covered by the IMU
  std::optional<bridge::gps::Geodetic> enu_origin;  // of the poses (none: no GNSS position)
};

struct BuildResult {
  std::vector<LogReport> logs;
  std::uint64_t samples = 0;
  std::uint64_t shards = 0;
  std::string manifest_sha256;
  bool damaged() const;  // some log had errors
};

// Throws std::runtime_error for what stops the whole build (an unreadable file, an output
// directory in the way); damage inside a log does not throw.
BuildResult build_dataset(const DatasetConfig& cfg, const BuildOptions& options);

// Hex SHA-256 of bytes.
std::string sha256_hex(const std::uint8_t* data, std::size_t size);

// Array names of a shard, in the manifest's order (README.md).
const std::vector<std::string>& shard_arrays();

}  // namespace cahsor::dataset
