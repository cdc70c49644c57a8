#pragma once
// Reader of the weight-file container (models/FORMAT.md, version 2): reads the file once into
// 64-byte aligned memory and validates all of it (magic, version, table, names, dtype, shapes,
// offsets, per-tensor and file CRC-32, end magic, the provenance JSON and its "kind") before
// anything uses it. Every error is a WeightFileError whose message names the file and, where
// there is one, the tensor or the byte offset.
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/models/json.hpp"

namespace cahsor::models {

inline constexpr std::uint32_t kFormatVersion = 2;

class WeightFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// 64-byte aligned, zero-initialised float storage; the only allocation primitive of the models
// library (all of it happens at start-up).
class AlignedFloats {
 public:
  AlignedFloats() = default;
  explicit AlignedFloats(std::size_t n);
  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  float& operator[](std::size_t i) { return data_[i]; }
  const float& operator[](std::size_t i) const { return data_[i]; }

 private:
  struct Free {
    void operator()(float* p) const;
  };
  std::unique_ptr<float[], Free> data_;
  std::size_t size_ = 0;
};

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc = 0);

struct TensorView {
  std::string name;
  std::uint32_t ndim = 0;
  std::uint32_t shape[4] = {0, 0, 0, 0};
  const float* data = nullptr;
  std::size_t count = 0;
  std::uint64_t offset = 0;  // byte offset of the data in the file
  std::string shape_string() const;
  // "tensor 'NAME' element I (byte B)", for error messages.
  std::string where(std::size_t element) const;
};

class WeightFile {
 public:
  // Throws WeightFileError (file cannot be read, or any rule of FORMAT.md broken).
  static WeightFile load(const std::string& path);
  // Same checks on bytes already in memory; `label` names them in errors.
  static WeightFile parse(std::span<const std::byte> bytes, const std::string& label);

  const std::string& path() const { return path_; }
  // The provenance JSON text, and parsed (checked: an object with a string "kind").
  const std::string& provenance() const { return provenance_; }
  const JsonValue& provenance_json() const { return provenance_json_; }
  // Byte offset of the provenance text in the file (JSON offsets are relative to it).
  std::uint64_t provenance_offset() const { return provenance_offset_; }
  // The provenance "kind" ("cahsor-weights", "cahsor-golden", "cahsor-kernels").
  const std::string& kind() const { return kind_; }
  const std::vector<TensorView>& tensors() const { return tensors_; }
  const TensorView* find(std::string_view name) const;
  // The tensor with exactly this shape; throws naming the file and tensor otherwise.
  const TensorView& get(std::string_view name, std::initializer_list<std::uint32_t> shape) const;

 private:
  std::string path_;
  std::string provenance_;
  JsonValue provenance_json_;
  std::uint64_t provenance_offset_ = 0;
  std::string kind_;
  AlignedFloats storage_;
  std::vector<TensorView> tensors_;
};

}  // namespace cahsor::models
