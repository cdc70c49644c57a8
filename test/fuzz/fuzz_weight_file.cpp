// libFuzzer: the weight-file loader (models/FORMAT.md). Arbitrary bytes either parse or throw
// WeightFileError naming the label; anything else (another exception, a crash, a sanitizer report,
// a leak) is a finding. When parse succeeds every view is checked against the raw bytes: its
// offset and size from the input's own tensor table, its contents, its name and its shape, so a
// view that points outside its tensor (or the file) is caught. Each input is parsed as given and
// once more with its CRCs recomputed, so mutations of the structure reach the checks after them.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/models/weights.hpp"

namespace models = cahsor::models;

namespace {
constexpr std::string_view kLabel = "fuzz.cahw";

template <class T>
T raw(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

void check(bool ok) {
  if (!ok) std::abort();
}

// get() with the view's own shape must return the view; with another shape it must refuse.
void check_get(const models::WeightFile& wf, const models::TensorView& t) {
  const std::uint32_t* s = t.shape;
  const models::TensorView* got = nullptr;
  switch (t.ndim) {
    case 1:
      got = &wf.get(t.name, {s[0]});
      break;
    case 2:
      got = &wf.get(t.name, {s[0], s[1]});
      break;
    case 3:
      got = &wf.get(t.name, {s[0], s[1], s[2]});
      break;
    case 4:
      got = &wf.get(t.name, {s[0], s[1], s[2], s[3]});
      break;
    default:
      std::abort();
  }
  check(got == &t);
  try {
    (void)wf.get(t.name, {s[0] + 1});
    std::abort();
  } catch (const models::WeightFileError&) {
  }
}

void walk(const models::WeightFile& wf, const std::uint8_t* data, std::size_t size) {
  const auto count = raw<std::uint32_t>(data + 12);
  const auto prov_offset = raw<std::uint64_t>(data + 32);
  const auto prov_size = raw<std::uint64_t>(data + 40);
  const auto data_offset = raw<std::uint64_t>(data + 48);
  check(wf.path() == kLabel);
  check(wf.tensors().size() == count);
  check(prov_offset <= size && prov_size <= size - prov_offset);
  check(wf.provenance().size() == prov_size);
  check(std::memcmp(wf.provenance().data(), data + prov_offset, prov_size) == 0);
  check(wf.kind().size() <= wf.provenance().size());

  std::set<std::string> names;
  const std::byte* base = nullptr;  // where the loader's copy of byte 0 is, from tensor 0
  for (std::size_t i = 0; i < wf.tensors().size(); ++i) {
    check(64 + 128 * (i + 1) <= size);
    const models::TensorView& t = wf.tensors()[i];
    const std::uint8_t* entry = data + 64 + 128 * i;

    check(!t.name.empty() && t.name.size() <= 79 && names.insert(t.name).second);
    check(std::memcmp(entry, t.name.data(), t.name.size()) == 0 && entry[t.name.size()] == 0);
    for (char c : t.name) {
      check((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
            c == '_' || c == '.');
    }
    check(wf.find(t.name) == &t);

    check(t.ndim >= 1 && t.ndim <= 4);
    std::uint64_t elems = 1;
    for (std::size_t d = 0; d < 4; ++d) {
      check(t.shape[d] == raw<std::uint32_t>(entry + 88 + 4 * d));
      if (d < t.ndim) {
        check(t.shape[d] >= 1);
        elems *= t.shape[d];
      } else {
        check(t.shape[d] == 0);
      }
    }
    check(t.count == elems);
    check(t.shape_string().size() >= 3);
    check_get(wf, t);

    // The view is exactly the table's [offset, offset + nbytes), inside the data section.
    const auto offset = raw<std::uint64_t>(entry + 104);
    const auto nbytes = raw<std::uint64_t>(entry + 112);
    check(nbytes == 4 * elems);
    check(offset % 64 == 0 && offset >= data_offset && offset <= size - 8 &&
          nbytes <= size - 8 - offset);
    const auto* view = reinterpret_cast<const std::byte*>(t.data);
    check(view != nullptr && reinterpret_cast<std::uintptr_t>(view) % 64 == 0);
    if (base == nullptr) base = view - offset;
    check(view == base + offset);
    // Every byte of the view is compared (ASan's memcmp checks the whole range of both).
    check(std::memcmp(t.data, data + offset, nbytes) == 0);
  }
  check(wf.find("") == nullptr);
}

void parse_and_walk(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const models::WeightFile wf = models::WeightFile::parse(bytes, std::string(kLabel));
    walk(wf, data, size);
  } catch (const models::WeightFileError& e) {
    // The message names the file first.
    const std::string_view what = e.what();
    check(what.starts_with(kLabel) && what.substr(kLabel.size()).starts_with(": "));
  }
}

// The CRCs stop nearly every mutation before the structural checks; a copy whose tensor and file
// CRCs are recomputed (wherever the table puts them inside the file) gets past them.
std::vector<std::uint8_t> with_crcs_fixed(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> b(data, data + size);
  const auto count = raw<std::uint32_t>(b.data() + 12);
  for (std::size_t i = 0; i < count && 64 + 128 * (i + 1) <= size; ++i) {
    std::uint8_t* e = b.data() + 64 + 128 * i;
    const auto offset = raw<std::uint64_t>(e + 104);
    const auto nbytes = raw<std::uint64_t>(e + 112);
    if (offset > size || nbytes > size - offset) continue;
    const std::uint32_t crc = models::crc32(b.data() + offset, nbytes);
    std::memcpy(e + 120, &crc, 4);
  }
  const std::uint32_t crc = models::crc32(b.data(), size - 8);
  std::memcpy(b.data() + size - 8, &crc, 4);
  return b;
}
}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  parse_and_walk(data, size);
  if (size < 64 + 8) return 0;  // no header
  const std::vector<std::uint8_t> fixed = with_crcs_fixed(data, size);
  if (std::memcmp(fixed.data(), data, size) != 0) parse_and_walk(fixed.data(), size);
  return 0;
}
