#include "cahsor/sim/faults.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iterator>
#include <sstream>

#include "cahsor/sim/config.hpp"

namespace cahsor::sim {

namespace {
constexpr double kCommanderMaxSpeed = 4.8;  // the Hunter SE's 0x111 range

constexpr const char* kKindNames[] = {"drop",   "delay",   "duplicate", "corrupt", "unplug",
                                      "busoff", "vehicle", "freeze",    "fix",     "commander"};
constexpr const char* kTargetNames[] = {"can", "imu", "gps", "camera", "vehicle", "rc"};
static_assert(std::size(kKindNames) == static_cast<std::size_t>(FaultKind::kCommander) + 1);
static_assert(std::size(kTargetNames) == static_cast<std::size_t>(FaultTarget::kRc) + 1);

// The names, in the order of the enums (one table each way).
FaultKind kind_from(const std::string& s, const std::string& where) {
  for (std::size_t i = 0; i < std::size(kKindNames); ++i) {
    if (s == kKindNames[i]) return static_cast<FaultKind>(i);
  }
  throw ConfigError(where + ": unknown fault kind '" + s +
                    "' (drop delay duplicate corrupt unplug busoff vehicle freeze fix commander)");
}
FaultTarget target_from(const std::string& s, const std::string& where) {
  for (std::size_t i = 0; i < std::size(kTargetNames); ++i) {
    if (s == kTargetNames[i]) return static_cast<FaultTarget>(i);
  }
  throw ConfigError(where + ": unknown fault target '" + s + "' (can imu gps camera vehicle rc)");
}
void check(const Fault& f, const std::string& where) {
  if (!(f.end > f.start)) throw ConfigError(where + ": end must be after start");
  const bool stream = f.target == FaultTarget::kCan || f.target == FaultTarget::kImu ||
                      f.target == FaultTarget::kGps;
  bool ok = true;
  switch (f.kind) {
    case FaultKind::kDrop:
    case FaultKind::kDelay:
    case FaultKind::kDuplicate:
    case FaultKind::kCorrupt:
      ok = stream;
      break;
    case FaultKind::kUnplug:
      ok = f.target == FaultTarget::kImu || f.target == FaultTarget::kGps ||
           f.target == FaultTarget::kCamera || f.target == FaultTarget::kRc;
      break;
    case FaultKind::kBusOff:
      ok = f.target == FaultTarget::kCan;
      break;
    case FaultKind::kVehicle:
      ok = f.target == FaultTarget::kVehicle;
      break;
    case FaultKind::kFreeze:
      ok = f.target == FaultTarget::kCamera || f.target == FaultTarget::kRc;
      break;
    case FaultKind::kFix:
      ok = f.target == FaultTarget::kGps;
      break;
    case FaultKind::kCommander:
      ok = f.target == FaultTarget::kCan;
      if (ok && !(std::abs(f.value) <= kCommanderMaxSpeed))
        throw ConfigError(where + ": a commander's speed (VALUE) must be within ±4.8 m/s");
      break;
  }
  if (!ok) throw ConfigError(where + ": this fault kind does not apply to that target");
}
}  // namespace

std::string to_string(const Fault& f) {
  std::ostringstream o;
  o << kKindNames[static_cast<std::size_t>(f.kind)] << ':'
    << kTargetNames[static_cast<std::size_t>(f.target)] << ':' << f.start << ':' << f.end << ':'
    << f.value;
  return o.str();
}

Fault parse_fault(const std::string& spec) {
  std::vector<std::string> parts;
  std::stringstream ss(spec);
  std::string p;
  while (std::getline(ss, p, ':'))
    parts.push_back(p);
  const std::string where = "fault '" + spec + "'";
  if (parts.size() < 4 || parts.size() > 5)
    throw ConfigError(where + ": expected KIND:TARGET:START:END[:VALUE]");
  Fault f{kind_from(parts[0], where), target_from(parts[1], where)};
  try {
    f.start = std::stod(parts[2]);
    f.end = std::stod(parts[3]);
    if (parts.size() == 5) f.value = std::stod(parts[4]);
  } catch (const std::exception&) {
    throw ConfigError(where + ": START, END and VALUE must be numbers");
  }
  check(f, where);
  return f;
}

std::vector<Fault> load_faults(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
  std::vector<Fault> out;
  const YAML::Node list = root["faults"];
  if (!list) return out;
  if (!list.IsSequence()) throw ConfigError(path + ": faults: expected a list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = path + ": faults[" + std::to_string(i) + "]";
    const YAML::Node n = list[i];
    if (!n["kind"] || !n["target"] || !n["start"] || !n["end"]) {
      throw ConfigError(where + ": needs kind, target, start, end");
    }
    for (const auto& kv : n) {
      const auto k = kv.first.as<std::string>();
      if (k != "kind" && k != "target" && k != "start" && k != "end" && k != "value") {
        throw ConfigError(where + ": unknown key '" + k + "'");
      }
    }
    Fault f{kind_from(n["kind"].as<std::string>(), where),
            target_from(n["target"].as<std::string>(), where)};
    try {
      f.start = n["start"].as<double>();
      f.end = n["end"].as<double>();
      if (n["value"]) f.value = n["value"].as<double>();
    } catch (const YAML::Exception& e) {
      throw ConfigError(where + ": " + e.msg);
    }
    check(f, where);
    out.push_back(f);
  }
  return out;
}

std::optional<double> FaultSchedule::active(FaultKind k, FaultTarget t, double time) const {
  for (const auto& f : faults_) {
    if (f.kind == k && f.target == t && time >= f.start && time < f.end) return f.value;
  }
  return std::nullopt;
}

}  // namespace cahsor::sim
