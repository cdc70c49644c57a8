// Parts of the builder: sample-time regularisation, .npy headers, the configuration's errors.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <random>

#include "cahsor/dataset/config.hpp"
#include "cahsor/dataset/npy.hpp"
#include "cahsor/dataset/recording.hpp"

using namespace cahsor::dataset;

TEST_CASE("IMU times: serial reads that carry several samples are put back on the sensor's clock") {
  // 200 Hz samples, read in bursts of 1..4 (each burst stamped when its read returned), the
  // sensor's clock 50 ppm fast against the host's.
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> burst(1, 4);
  std::uniform_real_distribution<double> late(0.0, 0.002);
  const double period = 0.005 * (1 - 50e-6);
  std::vector<double> truth, rx;
  for (int i = 0; i < 2000;) {
    const int n = burst(rng);
    const double arrive = 10.0 + (i + n - 1) * period + late(rng);
    for (int k = 0; k < n && i < 2000; ++k, ++i) {
      truth.push_back(10.0 + i * period);
      rx.push_back(arrive);
    }
  }
  const auto t = regularise_times(rx, 0.005);
  double worst_rx = 0, worst = 0;
  // The lower envelope has an offset of the smallest lateness: compare differences.
  for (std::size_t i = 1; i < t.size(); ++i) {
    worst_rx = std::max(worst_rx, std::abs((rx[i] - rx[i - 1]) - (truth[i] - truth[i - 1])));
    worst = std::max(worst, std::abs((t[i] - t[i - 1]) - (truth[i] - truth[i - 1])));
  }
  CHECK(worst_rx > 0.01);
  CHECK(worst < 0.05 * 0.005);  // within 5 % of a period, from steps of up to 4 periods
  // A gap starts a new run: the samples after it are not pulled back over it.
  std::vector<double> g = {0.0, 0.005, 0.010, 0.5, 0.505, 0.510};  // 0.49 s of nothing
  const auto tg = regularise_times(g, 0.005);
  CHECK(tg[3] == Approx(0.5));
  CHECK(tg[2] == Approx(0.010));
}

TEST_CASE("npy: headers are 64-byte aligned and read back") {
  const std::string h = npy_header("<f4", {3, 400, 3});
  CHECK(h.size() % 64 == 0);
  CHECK(h.substr(0, 6) == "\x93NUMPY");
  CHECK(h.find("'shape': (3, 400, 3), }") != std::string::npos);
  CHECK(npy_header("|u1", {7}).find("'shape': (7,), }") != std::string::npos);
  const std::string path = std::string(CAHSOR_BINARY_DIR) + "/dataset_unit_npy.npy";
  {
    std::ofstream f(path, std::ios::binary);
    const std::string hh = npy_header("<u2", {2, 2});
    f.write(hh.data(), static_cast<long>(hh.size()));
    const std::uint16_t v[4] = {1, 2, 3, 65535};
    f.write(reinterpret_cast<const char*>(v), sizeof v);
  }
  const NpyArray a = read_npy(path);
  CHECK(a.descr == "<u2");
  CHECK(a.shape == std::vector<std::uint64_t>{2, 2});
  REQUIRE(a.data.size() == 8);
  CHECK(a.data[6] == 0xFF);
  {
    std::ofstream f(path, std::ios::binary | std::ios::app);
    f.put('x');
  }
  CHECK_THROWS_WITH(read_npy(path), Catch::Contains("data bytes"));
  std::remove(path.c_str());
}

TEST_CASE("dataset configuration: errors name the file, the line and the key") {
  const std::string vehicle = std::string(CAHSOR_SOURCE_DIR_FOR_TESTS) + "/config/sim.yaml";
  const std::string path = std::string(CAHSOR_BINARY_DIR) + "/dataset_unit_config.yaml";
  auto write = [&](const std::string& text) {
    std::ofstream f(path);
    f << text;
  };
  write("views:\n  min_visible: 0.8\n  max: 4\n");
  const DatasetConfig ok = load_dataset_config(vehicle, path);
  CHECK(ok.min_visible == Approx(0.8));
  CHECK(ok.max_views == 4);
  CHECK(ok.calibration.intrinsics.width == 160);  // from the vehicle file
  write("views:\n  min_visble: 0.8\n");
  CHECK_THROWS_WITH(load_dataset_config(vehicle, path),
                    Catch::Contains("dataset_unit_config.yaml:2:3: views.min_visble: unknown key"));
  write("sampling:\n  horizon_s: 9\n");
  CHECK_THROWS_WITH(load_dataset_config(vehicle, path),
                    Catch::Contains(":2:14: sampling.horizon_s: 9 is out of range"));
  write("held_out_regions:\n  - name: a\n    polygon_lat_lon_deg: [[1, 2], [3, 4]]\n");
  CHECK_THROWS_WITH(load_dataset_config(vehicle, path), Catch::Contains("at least 3"));
  // A vehicle file without the camera calibration cannot be cut through.
  CHECK_THROWS_WITH(
      load_dataset_config(std::string(CAHSOR_SOURCE_DIR_FOR_TESTS) + "/config/vehicle.yaml", ""),
      Catch::Contains("vehicle.yaml: camera.calibration: missing"));
  std::remove(path.c_str());
}
