// The data-collection log: an lcm-logger compatible event log with the daemon's channels and types
// (daemon/lcmtypes/CHANNELS.md), whose raw channels re-parse with the project's own decoders.
#include <catch2/catch.hpp>

#include <lcm/lcm-cpp.hpp>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/gps/ubx.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "cahsor/can_frame_batch_t.hpp"
#include "cahsor/image_t.hpp"
#include "cahsor/imu_sample_t.hpp"
#include "cahsor/serial_chunk_t.hpp"
#include "cahsor/sim/runner.hpp"
#include "cahsor/sim/sensors.hpp"
#include "cahsor/sim/simulation.hpp"
#include "cahsor/sim_truth_t.hpp"
#include "cahsor/vehicle_state_t.hpp"

using namespace cahsor::sim;
namespace hunter = cahsor::bridge::hunter;
namespace wit = cahsor::bridge::imu::witmotion;

TEST_CASE("sim recording: collect writes the daemon's channels, raw bytes re-parse", "[sim]") {
  RunOptions o;
  o.mode = "collect";
  o.driver = "collect";
  o.duration = 2.0;
  o.log = std::string(CAHSOR_BINARY_DIR) + "/sim_test_collect.lcmlog";
  const RunResult r = run(o);
  REQUIRE(r.sim_s == Approx(2.0).margin(0.01));

  lcm::LogFile log(o.log, "r");
  REQUIRE(log.good());
  std::map<std::string, int> count;
  std::int64_t prev_ts = 0;
  double az_sum = 0, load_sum = 0, max_mu_err = 0;
  int az_n = 0, truth_n = 0;
  bool truth_ok = true;
  const SimConfig world = run_config(o);
  const TerrainField field(world.course, world.seed);
  bool monotonic = true, imu_ok = true, raw_ok = true, pvt_ok = false, motion_seen = false,
       jpeg_ok = false;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    ++count[ev->channel];
    monotonic = monotonic && ev->timestamp >= prev_ts;
    prev_ts = ev->timestamp;
    if (ev->channel == "CAHSOR_IMU") {
      cahsor::imu_sample_t m{};
      REQUIRE(m.decode(ev->data, 0, ev->datalen) == ev->datalen);
      // On the ground: gravity on average, bumps (rocks) but no blow-up.
      imu_ok = imu_ok && std::abs(m.accel_mps2[2] - 9.81) < 40.0;
      az_sum += m.accel_mps2[2];
      ++az_n;
    } else if (ev->channel == "CAHSOR_IMU_RAW") {
      cahsor::serial_chunk_t c;
      REQUIRE(c.decode(ev->data, 0, ev->datalen) == ev->datalen);
      REQUIRE(c.num_bytes % 11 == 0);
      for (int off = 0; off < c.num_bytes; off += 11) {
        const std::span<const std::uint8_t> p(c.data.data() + off, 11);
        raw_ok = raw_ok && p[0] == wit::kHeader && wit::checksum(p.first(10)) == p[10];
      }
    } else if (ev->channel == "CAHSOR_GPS_RAW") {
      cahsor::serial_chunk_t c;
      REQUIRE(c.decode(ev->data, 0, ev->datalen) == ev->datalen);
      REQUIRE(c.num_bytes > 100);
      REQUIRE(c.data[0] == 0xB5);
      REQUIRE(c.data[1] == 0x62);
      const auto pvt = cahsor::bridge::gps::ubx::decode_nav_pvt({c.data.data() + 6, 92});
      REQUIRE(pvt.has_value());
      pvt_ok = std::abs(pvt->lat_1e7deg * 1e-7 - 38.83) < 0.01 && pvt->carr_soln() == 2;
    } else if (ev->channel == "CAHSOR_CAN_RX") {
      cahsor::can_frame_batch_t b;
      REQUIRE(b.decode(ev->data, 0, ev->datalen) == ev->datalen);
      for (const auto& f : b.frames) {
        cahsor::bridge::CanFrame cf;
        cf.can_id = static_cast<std::uint32_t>(f.id);
        cf.dlc = static_cast<std::uint8_t>(f.dlc);
        for (int k = 0; k < 8; ++k)
          cf.data[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(f.data[k]);
        const auto d = hunter::HunterCodec::decode_frame(cf);
        REQUIRE(d.ok());
        motion_seen = motion_seen || std::holds_alternative<hunter::MotionState>(*d.message);
      }
    } else if (ev->channel == "CAHSOR_SIM_TRUTH") {
      // The world it is in, and the ground truth under the vehicle: the field at its position
      // (looked up every 2 cm of travel), the terrain id naming the same type.
      cahsor::sim_truth_t m{};
      REQUIRE(m.decode(ev->data, 0, ev->datalen) == ev->datalen);
      truth_ok = truth_ok && m.world_set == "train" && m.world_seed == 1 &&
                 m.terrain == terrain_name(static_cast<TerrainType>(m.terrain_id)) &&
                 m.centre.terrain_id == m.terrain_id;
      const SurfaceProps p = field.at(m.pos_enu_m[0], m.pos_enu_m[1]);
      if (p.type == static_cast<TerrainType>(m.centre.terrain_id))
        max_mu_err =
            std::max(max_mu_err, std::abs(p.friction - static_cast<double>(m.centre.friction)));
      double load = 0;
      for (int w = 0; w < 4; ++w) {
        load += m.wheel_load_n[w];
        truth_ok = truth_ok && m.wheel[w].friction > 0 && m.wheel[w].contact_timeconst_s > 0;
      }
      load_sum += load;
      ++truth_n;
    } else if (ev->channel == "CAHSOR_CAMERA") {
      cahsor::image_t im;
      REQUIRE(im.decode(ev->data, 0, ev->datalen) == ev->datalen);
      const cv::Mat m =
          cv::imdecode(std::vector<std::uint8_t>(im.data.begin(), im.data.end()), cv::IMREAD_COLOR);
      jpeg_ok = !m.empty() && m.cols == im.width && m.rows == im.height;
    }
  }
  CHECK(monotonic);
  CHECK(imu_ok);
  CHECK(truth_ok);
  CHECK(max_mu_err < 0.05);
  // The tyres carry the vehicle's weight on average.
  CHECK(load_sum / truth_n == Approx(world.vehicle.mass * 9.81).epsilon(0.1));
  INFO("mean acc z " << az_sum / az_n << " over " << az_n);
  CHECK(az_sum / az_n == Approx(9.81).margin(0.5));
  CHECK(raw_ok);
  CHECK(pvt_ok);
  CHECK(motion_seen);
  CHECK(jpeg_ok);
  CHECK(count["CAHSOR_IMU"] == 400);            // 200 Hz
  CHECK(count["CAHSOR_GPS"] == 20);             // 10 Hz
  CHECK(count["CAHSOR_CAMERA"] == 20);          // 10 Hz
  CHECK(count["CAHSOR_VEHICLE_STATE"] == 100);  // 50 Hz
  for (const char* ch : {"CAHSOR_IMU_RAW", "CAHSOR_GPS_RAW", "CAHSOR_CAN_RX", "CAHSOR_CAN_TX",
                         "CAHSOR_HUMAN_CMD", "CAHSOR_CMD", "CAHSOR_SIM_TRUTH"}) {
    INFO(ch);
    CHECK(count[ch] > 0);
  }
}

TEST_CASE("sim camera: the true pose moves the ground in the image", "[sim]") {
  const SimConfig c = load_default_config(3, default_config_dir() + "/course_test.yaml");
  Terrain terrain(c.course, 3);
  Camera cam(c.sensors.camera, terrain);
  TruthState s;
  s.pos = {8.0, 8.0, 0.13};
  auto sky_rows = [](const Image& im) {
    int n = 0;
    for (int v = 0; v < im.height; ++v) {
      const std::uint8_t* p = &im.bgr[static_cast<std::size_t>(v * im.width * 3)];
      n += (p[0] == 235 && p[1] == 200 && p[2] == 170) ? 1 : 0;  // left column is sky
    }
    return n;
  };
  const Image level = cam.render(s, 0);
  // Nose up by 0.5 rad (pitch about body y, ENU: negative = nose up): the horizon drops into view.
  const double p = -0.5;
  s.quat = {std::cos(p / 2), 0, std::sin(p / 2), 0};
  const Image up = cam.render(s, 0);
  // 30° down-tilt, 37° vertical half-FOV: a strip of sky at the top when level, far more nose up.
  CHECK(sky_rows(level) < 20);
  CHECK(sky_rows(up) > sky_rows(level) + 30);
  // Roll: the left and right halves see different ground distances; the image changes.
  s.quat = {std::cos(0.15), std::sin(0.15), 0, 0};
  CHECK(cam.render(s, 0).bgr != level.bgr);
  // Wet (lush) grass looks greener than pavement: a view where the truth says it is wet.
  TruthState g;
  double wettest = -1;
  for (double x = 17; x < 29; x += 0.5) {
    for (double y = 3; y < 13; y += 0.5) {
      const double w = terrain.surface_at(x + 1.5, y).wetness;
      if (w > wettest) {
        wettest = w;
        g.pos = {x, y, 0.13};
      }
    }
  }
  REQUIRE(wettest >= 0.5);
  const Image grass = cam.render(g, 0);
  auto mean_g_minus_r = [](const Image& im) {
    double d = 0;
    for (std::size_t i = 0; i < im.bgr.size(); i += 3)
      d += im.bgr[i + 1] - im.bgr[i + 2];
    return d / static_cast<double>(im.bgr.size() / 3);
  };
  CHECK(mean_g_minus_r(grass) > mean_g_minus_r(level) + 20);
}
