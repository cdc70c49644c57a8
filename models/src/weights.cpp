#include "cahsor/models/weights.hpp"

#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <set>
#include <sstream>

namespace cahsor::models {

namespace {
// Whole 64-byte lines plus one spare line, so vector kernels may read a little past the end.
std::size_t round_up_bytes(std::size_t n) {
  return (n * sizeof(float) + 63) / 64 * 64 + 64;
}
}  // namespace

AlignedFloats::AlignedFloats(std::size_t n) : size_(n) {
  const std::size_t bytes = round_up_bytes(n);
  void* p = std::aligned_alloc(64, bytes);
  if (p == nullptr) throw std::bad_alloc();
  std::memset(p, 0, bytes);
  data_.reset(static_cast<float*>(p));
}

void AlignedFloats::Free::operator()(float* p) const {
  std::free(p);
}

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k)
        c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i)
    crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

std::string TensorView::where(std::size_t element) const {
  return "tensor '" + name + "' element " + std::to_string(element) + " (byte " +
         std::to_string(offset + 4 * element) + ")";
}

std::string TensorView::shape_string() const {
  std::string s = "[";
  for (std::uint32_t i = 0; i < ndim; ++i) {
    if (i != 0) s += ",";
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

namespace {

constexpr std::size_t kHeader = 64;
constexpr std::size_t kEntry = 128;
constexpr std::size_t kTrailer = 8;

template <class T>
T rd(const std::byte* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // little-endian host (x86-64, aarch64)
  return v;
}

[[noreturn]] void fail(const std::string& label, const std::string& what) {
  throw WeightFileError(label + ": " + what);
}

std::string hex(std::uint32_t v) {
  std::ostringstream s;
  s << "0x" << std::hex << v;
  return s.str();
}

// The provenance block (FORMAT.md §1.5): strict JSON, an object whose "kind" is a string and
// whose "format_version", where present, is this reader's.
void parse_provenance(WeightFile& wf, const std::string& label, std::uint64_t at, JsonValue& json,
                      std::string& kind) {
  const std::string& text = wf.provenance();
  try {
    json = parse_json(text);
  } catch (const JsonError& e) {
    fail(label, "provenance JSON at byte " + std::to_string(at + e.offset()) + ": " + e.what());
  }
  if (!json.is(JsonValue::Type::kObject)) {
    fail(label, "provenance at byte " + std::to_string(at) + " is not a JSON object");
  }
  const JsonValue* k = json.find("kind");
  if (k == nullptr || !k->is(JsonValue::Type::kString)) {
    fail(label, "provenance key 'kind' missing or not a string (provenance at byte " +
                    std::to_string(at) + ")");
  }
  kind = k->string();
  const JsonValue* v = json.find("format_version");
  if (v != nullptr && !(v->is(JsonValue::Type::kNumber) && v->number() == kFormatVersion)) {
    fail(label, "provenance key 'format_version' at byte " + std::to_string(at + v->offset()) +
                    " is not the header's " + std::to_string(kFormatVersion));
  }
}

}  // namespace

WeightFile WeightFile::parse(std::span<const std::byte> bytes, const std::string& label) {
  WeightFile wf;
  wf.path_ = label;
  const std::size_t size = bytes.size();
  if (size < kHeader + kEntry + kTrailer) {
    fail(label, "truncated: " + std::to_string(size) + " bytes is smaller than any valid file");
  }
  // Own aligned copy: tensor data offsets are multiples of 64, so the views are aligned too.
  wf.storage_ = AlignedFloats((size + 3) / 4);
  auto* base = reinterpret_cast<std::byte*>(wf.storage_.data());
  std::memcpy(base, bytes.data(), size);
  const std::byte* b = base;

  if (std::memcmp(b, "CAHSORWT", 8) != 0) fail(label, "bad magic at byte 0 (want CAHSORWT)");
  const auto version = rd<std::uint32_t>(b + 8);
  if (version != kFormatVersion) {
    fail(label, "format_version " + std::to_string(version) + " at byte 8, this reader reads " +
                    std::to_string(kFormatVersion) +
                    (version == 1 ? " (a version-1 file: re-export it, models/FORMAT.md)" : ""));
  }
  const auto count = rd<std::uint32_t>(b + 12);
  const auto table_offset = rd<std::uint64_t>(b + 16);
  const auto table_size = rd<std::uint64_t>(b + 24);
  const auto prov_offset = rd<std::uint64_t>(b + 32);
  const auto prov_size = rd<std::uint64_t>(b + 40);
  const auto data_offset = rd<std::uint64_t>(b + 48);
  const auto file_size = rd<std::uint64_t>(b + 56);
  if (file_size != size) {
    fail(label, "header file_size " + std::to_string(file_size) + " but the file has " +
                    std::to_string(size) + " bytes (truncated or extended)");
  }
  if (count < 1 || count > 100000)
    fail(label, "tensor_count " + std::to_string(count) + " at byte 12");
  if (table_offset != kHeader || table_size != kEntry * count) {
    fail(label, "table_offset/table_size at bytes 16/24 do not match tensor_count");
  }
  // Compared by subtraction: a provenance_size near 2^64 would wrap prov_offset + prov_size and
  // pass a sum check (then the provenance copy throws std::length_error, not WeightFileError).
  if (prov_offset != kHeader + table_size || prov_size < 2 || prov_offset > size - kTrailer ||
      prov_size > size - kTrailer - prov_offset) {
    fail(label, "provenance_offset " + std::to_string(prov_offset) + " / provenance_size " +
                    std::to_string(prov_size) + " at bytes 32/40 out of range");
  }
  if (data_offset != (prov_offset + prov_size + 63) / 64 * 64 || data_offset > size - kTrailer) {
    fail(label, "data_offset " + std::to_string(data_offset) + " at byte 48 is wrong");
  }
  if (std::memcmp(b + size - 4, "CEND", 4) != 0) {
    fail(label, "bad end magic at byte " + std::to_string(size - 4) + " (want CEND; truncated?)");
  }

  std::set<std::string> names;
  std::uint64_t prev_end = data_offset;
  wf.tensors_.reserve(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::byte* e = b + kHeader + static_cast<std::size_t>(i) * kEntry;
    const std::string where = "tensor table entry " + std::to_string(i) + " (byte " +
                              std::to_string(kHeader + i * kEntry) + ")";
    const char* nm = reinterpret_cast<const char*>(e);
    std::size_t len = 0;
    while (len < 80 && nm[len] != '\0')
      ++len;
    if (len == 0 || len > 79) fail(label, where + ": name empty or not NUL-terminated");
    for (std::size_t j = len; j < 80; ++j) {
      if (nm[j] != '\0') fail(label, where + ": non-zero bytes after the name's NUL");
    }
    std::string name(nm, len);
    for (char c : name) {
      const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '.';
      if (!ok) fail(label, where + ": name has a character outside [A-Za-z0-9_.]");
    }
    const std::string tw = "tensor '" + name + "'";
    if (!names.insert(name).second) fail(label, tw + ": duplicate name");
    const auto dtype = rd<std::uint32_t>(e + 80);
    if (dtype != 1)
      fail(label, tw + ": dtype " + std::to_string(dtype) + ", only 1 (float32) is valid");
    TensorView t;
    t.name = name;
    t.ndim = rd<std::uint32_t>(e + 84);
    if (t.ndim < 1 || t.ndim > 4) fail(label, tw + ": ndim " + std::to_string(t.ndim));
    std::uint64_t elems = 1;
    for (std::uint32_t d = 0; d < 4; ++d) {
      t.shape[d] = rd<std::uint32_t>(e + 88 + 4 * d);
      if (d < t.ndim) {
        if (t.shape[d] == 0) fail(label, tw + ": zero dimension");
        elems *= t.shape[d];
        if (elems > (1ull << 32)) fail(label, tw + ": shape too large");
      } else if (t.shape[d] != 0) {
        fail(label, tw + ": unused shape dims must be 0");
      }
    }
    const auto offset = rd<std::uint64_t>(e + 104);
    const auto nbytes = rd<std::uint64_t>(e + 112);
    const auto crc = rd<std::uint32_t>(e + 120);
    if (rd<std::uint32_t>(e + 124) != 0) fail(label, tw + ": reserved field not 0");
    if (nbytes != 4 * elems)
      fail(label, tw + ": nbytes " + std::to_string(nbytes) + " != 4 * elements");
    if (offset % 64 != 0 || offset < prev_end || offset > size - kTrailer ||
        nbytes > size - kTrailer - offset) {
      fail(label, tw + ": data offset " + std::to_string(offset) +
                      " not 64-aligned, overlapping, or outside the data section (truncated?)");
    }
    prev_end = offset + nbytes;
    const std::uint32_t got = crc32(b + offset, nbytes);
    if (got != crc)
      fail(label, tw + ": CRC-32 mismatch (stored " + hex(crc) + ", data " + hex(got) + ")");
    t.data = reinterpret_cast<const float*>(b + offset);
    t.count = static_cast<std::size_t>(elems);
    t.offset = offset;
    wf.tensors_.push_back(std::move(t));
  }
  const std::uint32_t file_crc = crc32(b, size - kTrailer);
  const auto stored = rd<std::uint32_t>(b + size - kTrailer);
  if (file_crc != stored) {
    fail(label, "file CRC-32 mismatch (stored " + hex(stored) + ", computed " + hex(file_crc) +
                    "): header, table, provenance or padding damaged");
  }
  wf.provenance_.assign(reinterpret_cast<const char*>(b + prov_offset), prov_size);
  wf.provenance_offset_ = prov_offset;
  parse_provenance(wf, label, prov_offset, wf.provenance_json_, wf.kind_);
  return wf;
}

WeightFile WeightFile::load(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) fail(path, std::string("cannot open: ") + std::strerror(errno));
  const std::streamoff n = f.tellg();
  if (n < 0) fail(path, "cannot determine size");
  std::vector<std::byte> bytes(static_cast<std::size_t>(n));
  f.seekg(0);
  if (!f.read(reinterpret_cast<char*>(bytes.data()), n)) fail(path, "read failed");
  return parse(bytes, path);
}

const TensorView* WeightFile::find(std::string_view name) const {
  for (const auto& t : tensors_) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

const TensorView& WeightFile::get(std::string_view name,
                                  std::initializer_list<std::uint32_t> shape) const {
  const TensorView* t = find(name);
  if (t == nullptr) fail(path_, "tensor '" + std::string(name) + "' missing");
  bool ok = t->ndim == shape.size();
  std::uint32_t d = 0;
  std::string want = "[";
  for (std::uint32_t s : shape) {
    if (d != 0) want += ",";
    want += std::to_string(s);
    if (ok && t->shape[d] != s) ok = false;
    ++d;
  }
  want += "]";
  if (!ok) {
    fail(path_, "tensor '" + std::string(name) + "' has shape " + t->shape_string() +
                    ", expected " + want);
  }
  return *t;
}

}  // namespace cahsor::models
