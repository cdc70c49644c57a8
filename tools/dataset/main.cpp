// cahsor-dataset: recordings -> training shards (tools/dataset/README.md).
//   cahsor-dataset build --vehicle VEHICLE.yaml [--config DATASET.yaml] --out DIR
//                        [--progress | --no-progress] LOG...
//   cahsor-dataset strip IN OUT [--drop CHANNEL]...   (default: CAHSOR_SIM_TRUTH)
// Exit status: 0 built; 2 built, but a log was damaged (its errors name the file and byte
// offset; everything readable is in the shards); 1 nothing built (usage, configuration, files).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cahsor/dataset/config.hpp"
#include "cahsor/dataset/dataset.hpp"
#include "cahsor/dataset/strip.hpp"

using namespace cahsor::dataset;

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: cahsor-dataset build --vehicle VEHICLE.yaml [--config DATASET.yaml] "
               "--out DIR [--progress|--no-progress] LOG...\n"
               "       cahsor-dataset strip IN OUT [--drop CHANNEL]...\n");
  return 1;
}

// A one-line progress bar on stderr, redrawn at most 5 times a second.
class Bar {
 public:
  void operator()(const std::string& stage, std::uint64_t done, std::uint64_t total) {
    const auto now = std::chrono::steady_clock::now();
    if (stage != stage_) {
      if (!stage_.empty()) std::fputc('\n', stderr);
      stage_ = stage;
      start_ = now;
      last_ = {};
    }
    const bool end = total > 0 && done >= total;
    if (!end && now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    constexpr int kWidth = 30;
    const double f = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 0.0;
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i)
      bar[i] = i < static_cast<int>(f * kWidth) ? '#' : '.';
    bar[kWidth] = 0;
    std::fprintf(stderr, "\r%s [%s] %3.0f%% %llu/%llu  %.1f s  %.0f/s", stage.c_str(), bar,
                 100.0 * f, static_cast<unsigned long long>(done),
                 static_cast<unsigned long long>(total), s, s > 0 ? done / s : 0.0);
    if (end) std::fputc('\n', stderr), stage_.clear();
    std::fflush(stderr);
  }

 private:
  std::string stage_;
  std::chrono::steady_clock::time_point start_{}, last_{};
};

int build(int argc, char** argv) {
  std::string vehicle, config, out;
  std::vector<std::string> logs;
  bool progress = isatty(STDERR_FILENO) != 0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--vehicle")
      vehicle = val();
    else if (a == "--config")
      config = val();
    else if (a == "--out")
      out = val();
    else if (a == "--progress")
      progress = true;
    else if (a == "--no-progress")
      progress = false;
    else if (!a.empty() && a[0] == '-')
      throw std::runtime_error("unknown option " + a);
    else
      logs.push_back(a);
  }
  if (vehicle.empty() || out.empty() || logs.empty()) return usage();
  const DatasetConfig cfg = load_dataset_config(vehicle, config);
  BuildOptions o;
  o.logs = logs;
  o.out_dir = out;
  o.generator = "cahsor-dataset " CAHSOR_VERSION;
  Bar bar;
  if (progress) o.progress = std::ref(bar);
  const auto t0 = std::chrono::steady_clock::now();
  const BuildResult r = build_dataset(cfg, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const LogReport& l : r.logs) {
    for (const LogError& e : l.errors)
      std::fprintf(stderr, "cahsor-dataset: error: %s\n", e.describe().c_str());
    for (const LogError& e : l.warnings)
      std::fprintf(stderr, "cahsor-dataset: warning: %s\n", e.describe().c_str());
    std::fprintf(stderr,
                 "cahsor-dataset: %s: %.1f s recorded, %llu samples (read %.2f s, pose %.2f s, "
                 "samples %.2f s: %.0f samples/s)\n",
                 l.file.c_str(), l.span_s, static_cast<unsigned long long>(l.samples),
                 l.seconds_read, l.seconds_pose, l.seconds_samples,
                 l.seconds_samples > 0 ? static_cast<double>(l.samples) / l.seconds_samples : 0.0);
  }
  std::fprintf(stderr, "cahsor-dataset: %llu samples in %llu shards, %.2f s; manifest sha256 %s\n",
               static_cast<unsigned long long>(r.samples),
               static_cast<unsigned long long>(r.shards), s, r.manifest_sha256.c_str());
  return r.damaged() ? 2 : 0;
}

int strip(int argc, char** argv) {
  if (argc < 4) return usage();
  std::vector<std::string> drop;
  for (int i = 4; i < argc; ++i) {
    if (std::strcmp(argv[i], "--drop") != 0 || i + 1 >= argc) return usage();
    drop.emplace_back(argv[++i]);
  }
  if (drop.empty()) drop.emplace_back("CAHSOR_SIM_TRUTH");
  const StripResult r = strip_channels(argv[2], argv[3], drop);
  for (const LogError& e : r.errors)
    std::fprintf(stderr, "cahsor-dataset: error: %s\n", e.describe().c_str());
  std::fprintf(stderr, "cahsor-dataset: %s: kept %llu events, dropped %llu\n", argv[3],
               static_cast<unsigned long long>(r.kept), static_cast<unsigned long long>(r.dropped));
  return r.errors.empty() ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  try {
    const std::string cmd = argv[1];
    if (cmd == "build") return build(argc, argv);
    if (cmd == "strip") return strip(argc, argv);
    return usage();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cahsor-dataset: %s\n", e.what());
    return 1;
  }
}
