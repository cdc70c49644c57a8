#pragma once
// A strict JSON reader (RFC 8259) for the weight file's provenance block (models/FORMAT.md §1.5):
// UTF-8 checked, no duplicate keys, no NaN/Infinity, nesting at most kJsonMaxDepth, nothing after
// the value but whitespace. Runs at load time only (it allocates). Every value remembers the byte
// offset where it starts, so the loader can name where a wrong value sits in the file.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cahsor::models {

inline constexpr int kJsonMaxDepth = 64;

class JsonError : public std::runtime_error {
 public:
  JsonError(std::size_t offset, const std::string& what)
      : std::runtime_error(what), offset_(offset) {}
  // Byte offset of the fault in the parsed text.
  std::size_t offset() const { return offset_; }

 private:
  std::size_t offset_;
};

class JsonValue {
 public:
  enum class Type : std::uint8_t { kNull, kBool, kNumber, kString, kArray, kObject };

  Type type() const { return type_; }
  bool is(Type t) const { return type_ == t; }
  // Offsets of the value's first byte and one past its last in the parsed text.
  std::size_t offset() const { return offset_; }
  std::size_t end() const { return end_; }
  // Valid for the matching type only (the caller checks type() first).
  bool boolean() const { return bool_; }
  double number() const { return number_; }
  const std::string& string() const { return string_; }
  const std::vector<JsonValue>& items() const { return items_; }  // array elements, object values
  const std::vector<std::string>& keys() const { return keys_; }  // object keys, same order
  // The value of `key` in an object; nullptr when absent or not an object.
  const JsonValue* find(std::string_view key) const;

  static const char* type_name(Type t);

 private:
  friend class JsonParser;
  Type type_ = Type::kNull;
  std::size_t offset_ = 0, end_ = 0;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<std::string> keys_;
  std::vector<JsonValue> items_;
};

// Parses one JSON text; throws JsonError (offset, what) on the first fault.
JsonValue parse_json(std::string_view text);

}  // namespace cahsor::models
