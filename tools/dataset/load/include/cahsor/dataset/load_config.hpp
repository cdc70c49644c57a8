#pragma once
// Reads a DatasetConfig from its files: the vehicle configuration through cahsord's own loader (so
// it is checked exactly as the daemon checks it) and the dataset file, where every key has a
// default and an unknown key is an error naming the file, line and key (tools/dataset/README.md).
// A library of its own (cahsor_dataset_load), so that the builder's library needs neither the
// daemon nor yaml-cpp (the fuzz harness links it alone).

#include <stdexcept>
#include <string>

#include "cahsor/dataset/config.hpp"

namespace cahsor::dataset {

class DatasetConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads the vehicle configuration and the dataset file ("" = defaults only). Throws
// DatasetConfigError naming the file and key.
DatasetConfig load_dataset_config(const std::string& vehicle_yaml, const std::string& dataset_yaml);

}  // namespace cahsor::dataset
