#pragma once
// YAML reading for the sim's config loaders (private to cahsor_sim): every error names the file
// and the key.

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>

#include "cahsor/sim/config.hpp"

namespace cahsor::sim::yaml {

// Reads keys of one YAML map and rejects keys nobody asked for, so a typo is an error, not a
// silently ignored setting.
class Reader {
 public:
  Reader(YAML::Node node, std::string where) : node_(std::move(node)), where_(std::move(where)) {
    if (node_ && !node_.IsMap()) throw ConfigError(where_ + ": expected a map");
  }
  template <typename T>
  void get(const char* key, T& out) {
    seen_.insert(key);
    if (!node_ || !node_[key]) return;
    try {
      out = node_[key].template as<T>();
    } catch (const YAML::Exception& e) {
      throw ConfigError(where_ + "." + key + ": wrong type (" + e.msg + ")");
    }
  }
  template <typename T, std::size_t N>
  void get_array(const char* key, std::array<T, N>& out) {
    seen_.insert(key);
    if (!node_ || !node_[key]) return;
    const YAML::Node n = node_[key];
    if (!n.IsSequence() || n.size() != N) {
      throw ConfigError(where_ + "." + key + ": expected a list of " + std::to_string(N));
    }
    for (std::size_t i = 0; i < N; ++i) {
      try {
        out[i] = n[i].template as<T>();
      } catch (const YAML::Exception& e) {
        throw ConfigError(where_ + "." + key + "[" + std::to_string(i) + "]: " + e.msg);
      }
    }
  }
  // A range is [lo, hi] (lo <= hi) or one number (a constant).
  void get_range(const char* key, Range& out) {
    seen_.insert(key);
    if (!node_ || !node_[key]) return;
    const YAML::Node n = node_[key];
    try {
      if (n.IsScalar()) {
        out.lo = out.hi = n.as<double>();
      } else if (n.IsSequence() && n.size() == 2) {
        out.lo = n[0].as<double>();
        out.hi = n[1].as<double>();
      } else {
        throw ConfigError(where_ + "." + key + ": expected a number or [lo, hi]");
      }
    } catch (const YAML::Exception& e) {
      throw ConfigError(where_ + "." + key + ": wrong type (" + e.msg + ")");
    }
    if (!(out.lo <= out.hi)) throw ConfigError(where_ + "." + key + ": lo > hi");
  }
  YAML::Node child(const char* key) {
    seen_.insert(key);
    return node_ ? node_[key] : YAML::Node();
  }
  void finish() const {
    if (!node_) return;
    for (const auto& kv : node_) {
      const auto k = kv.first.as<std::string>();
      if (!seen_.count(k)) throw ConfigError(where_ + ": unknown key '" + k + "'");
    }
  }
  const std::string& where() const { return where_; }

 private:
  YAML::Node node_;
  std::string where_;
  std::set<std::string> seen_;
};

inline YAML::Node load_file(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

inline void check_positive(double v, const std::string& where) {
  if (!(v > 0.0)) throw ConfigError(where + ": must be > 0");
}

}  // namespace cahsor::sim::yaml
