// hunter-sim configuration errors name the file and the key.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <string>

#include "cahsor/sim/config.hpp"
#include "cahsor/sim/faults.hpp"

using namespace cahsor::sim;

namespace {
std::string write_tmp(const std::string& name, const std::string& text) {
  const std::string p = std::string(CAHSOR_BINARY_DIR) + "/" + name;
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST_CASE("sim config: the shipped files load", "[sim]") {
  const auto v = load_vehicle(default_config_dir() + "/vehicle_hunter_se.yaml");
  CHECK(v.mass == Approx(42.0));
  CHECK(v.wheelbase == Approx(0.55));
  const auto c = load_course(default_config_dir() + "/course_loop.yaml");
  CHECK(c.waypoints.size() == 6);
  const auto s = load_sensors(default_config_dir() + "/sensors.yaml");
  CHECK(s.imu.rate_hz == Approx(200.0));
}

TEST_CASE("sim config: unknown key and wrong type are named", "[sim]") {
  const auto p1 = write_tmp("sim_bad1.yaml", "vehicle:\n  mass: 42\n  wheelbsae: 0.5\n");
  CHECK_THROWS_WITH(load_vehicle(p1),
                    Catch::Contains("unknown key 'wheelbsae'") && Catch::Contains(p1));
  const auto p2 = write_tmp("sim_bad2.yaml", "vehicle:\n  mass: heavy\n");
  CHECK_THROWS_WITH(load_vehicle(p2), Catch::Contains("vehicle.mass"));
  const auto p3 =
      write_tmp("sim_bad3.yaml", "course:\n  rows: [\"PQ\"]\n  legend:\n    P: {type: pavement}\n");
  CHECK_THROWS_WITH(load_course(p3), Catch::Contains("'Q' not in legend"));
}

TEST_CASE("sim faults: CLI and YAML forms", "[sim]") {
  const Fault f = parse_fault("drop:can:5:8:0.5");
  CHECK(f.kind == FaultKind::kDrop);
  CHECK(f.target == FaultTarget::kCan);
  CHECK(f.value == Approx(0.5));
  CHECK_THROWS_WITH(parse_fault("busoff:imu:1:2"), Catch::Contains("does not apply"));
  CHECK_THROWS_WITH(parse_fault("drop:can:5"), Catch::Contains("KIND:TARGET:START:END"));
  const auto p = write_tmp("sim_faults.yaml",
                           "faults:\n  - {kind: unplug, target: imu, start: 1, end: 2}\n"
                           "  - {kind: vehicle, target: vehicle, start: 3, end: 4, value: 16}\n");
  const auto list = load_faults(p);
  REQUIRE(list.size() == 2);
  FaultSchedule s(list);
  CHECK(s.active(FaultKind::kUnplug, FaultTarget::kImu, 1.5).has_value());
  CHECK_FALSE(s.active(FaultKind::kUnplug, FaultTarget::kImu, 2.0).has_value());
  CHECK(*s.active(FaultKind::kVehicle, FaultTarget::kVehicle, 3.5) == Approx(16));
}

TEST_CASE("sim faults: camera and RC loss, a frozen RC, a second commander", "[sim]") {
  const Fault cam = parse_fault("unplug:camera:2:3");
  CHECK(cam.kind == FaultKind::kUnplug);
  CHECK(cam.target == FaultTarget::kCamera);
  CHECK(parse_fault("unplug:rc:2:3").target == FaultTarget::kRc);
  const Fault frozen = parse_fault("freeze:rc:4:5");
  CHECK(frozen.kind == FaultKind::kFreeze);
  CHECK(frozen.target == FaultTarget::kRc);
  const Fault cmd = parse_fault("commander:can:5:6:0.5");
  CHECK(cmd.kind == FaultKind::kCommander);
  CHECK(cmd.target == FaultTarget::kCan);
  CHECK(cmd.value == Approx(0.5));
  CHECK_THROWS_WITH(parse_fault("commander:imu:5:6:0"), Catch::Contains("does not apply"));
  CHECK_THROWS_WITH(parse_fault("commander:can:5:6:9"), Catch::Contains("within ±4.8 m/s"));
  CHECK_THROWS_WITH(parse_fault("freeze:gps:1:2"), Catch::Contains("does not apply"));
  CHECK_THROWS_WITH(parse_fault("unplug:vehicle:1:2"), Catch::Contains("does not apply"));
  CHECK_THROWS_WITH(parse_fault("drop:rc:1:2:1"), Catch::Contains("does not apply"));
  CHECK_THROWS_WITH(parse_fault("stall:rc:1:2"), Catch::Contains("unknown fault kind 'stall'"));
  CHECK_THROWS_WITH(parse_fault("freeze:lidar:1:2"),
                    Catch::Contains("unknown fault target 'lidar'"));
  const auto p = write_tmp("sim_faults_new.yaml",
                           "faults:\n  - {kind: commander, target: can, start: 1, end: 2, "
                           "value: 0}\n  - {kind: freeze, target: rc, start: 3, end: 4}\n");
  const auto list = load_faults(p);
  REQUIRE(list.size() == 2);
  CHECK(list[0].kind == FaultKind::kCommander);
  CHECK(list[0].value == Approx(0.0));
  CHECK(list[1].target == FaultTarget::kRc);
}

TEST_CASE("sim faults: to_string gives the CLI form back", "[sim]") {
  for (const char* spec : {"drop:can:5:8:0.5", "unplug:camera:2:3:1", "freeze:rc:4.5:6:1",
                           "commander:can:1:2:-0.25", "vehicle:vehicle:3:4:16", "fix:gps:1:9:0"}) {
    CHECK(to_string(parse_fault(spec)) == spec);
  }
}

TEST_CASE("sim faults: a channel drops, duplicates and delays by schedule", "[sim]") {
  FaultSchedule s;
  s.add(parse_fault("drop:imu:0:1:1.0"));
  s.add(parse_fault("duplicate:imu:1:2:1.0"));
  s.add(parse_fault("delay:imu:2:3:0.5"));
  FaultyChannel<int> ch(FaultTarget::kImu, s, 1, [](int& v, std::mt19937_64&) { v = -v; });
  ch.push(0.5, 1);
  CHECK(ch.ready(0.5).empty());
  ch.push(1.5, 2);
  CHECK(ch.ready(1.5) == std::vector<int>{2, 2});
  ch.push(2.5, 3);
  CHECK(ch.ready(2.9).empty());
  CHECK(ch.ready(3.0) == std::vector<int>{3});
  CHECK(ch.dropped() == 1);
}
