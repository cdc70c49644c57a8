// libFuzzer: the weight-file loader (models/FORMAT.md). Arbitrary bytes either parse or throw
// WeightFileError naming the label; anything else (another exception, a crash, a sanitizer report,
// a leak) is a finding. When parse succeeds every view is checked against the raw bytes: its
// offset and size from the input's own tensor table, its contents, its name and its shape, so a
// view that points outside its tensor (or the file) is caught; the provenance JSON tree is walked
// (every value's span inside the text and parsing again on its own), and the model metadata
// reader (provenance keys, label and novelty tensors, FORMAT.md §1.5, §3.8-3.9) and the model
// loader run on it: they too either accept or throw WeightFileError naming the label, and accepted
// novelty models give non-negative scores, never NaN. Each input is parsed as given and once more
// with its CRCs recomputed, so mutations of the structure reach the checks after them.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/models/json.hpp"
#include "cahsor/models/metadata.hpp"
#include "cahsor/models/networks.hpp"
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

void check_error(const models::WeightFileError& e) {
  // The message names the file first.
  const std::string_view what = e.what();
  check(what.starts_with(kLabel) && what.substr(kLabel.size()).starts_with(": "));
}

// Every value's [offset, end) lies inside its parent's and the text, and parses on its own.
void walk_json(const models::JsonValue& v, const std::string& text, std::size_t lo, std::size_t hi,
               int depth) {
  check(depth <= models::kJsonMaxDepth + 1);
  check(lo <= v.offset() && v.offset() < v.end() && v.end() <= hi && hi <= text.size());
  const models::JsonValue again = models::parse_json(text.substr(v.offset(), v.end() - v.offset()));
  check(again.type() == v.type());
  if (v.is(models::JsonValue::Type::kObject)) check(v.keys().size() == v.items().size());
  if (v.is(models::JsonValue::Type::kNumber)) check(std::isfinite(v.number()));
  for (const auto& item : v.items())
    walk_json(item, text, v.offset(), v.end(), depth + 1);
}

void check_metadata(const models::WeightFile& wf) {
  try {
    const models::ModelMetadata md = models::ModelMetadata::from(wf);
    check(!md.variant.empty() && !md.head_sets.empty());
    check(md.command_period_s > 0.0 && md.command_period_s < 10.0);
    for (std::size_t i = 1; i < md.quantile_levels.size(); ++i)
      check(md.quantile_levels[i] > md.quantile_levels[i - 1]);
    const models::Kernels& k = models::kernels_for(models::Isa::kScalar);
    for (models::HeadSet kind : models::kHeadSets) {
      const models::NoveltyModel& nm = md.novelty_model(kind);
      check(nm.rep() == models::head_rep_size(kind) && nm.rank() >= 1 && nm.rank() <= nm.rep());
      check(nm.quantiles().size() == md.quantile_levels.size());
      std::vector<float> x(static_cast<std::size_t>(nm.rep()), 0.03f);
      const float d = nm.distance(k, x.data());
      check(!std::isnan(d) && d >= 0.0f);  // +inf where the score overflows
    }
  } catch (const models::WeightFileError& e) {
    check_error(e);
  }
  try {
    (void)models::Model::from(wf, models::kernels_for(models::Isa::kScalar));
  } catch (const models::WeightFileError& e) {
    check_error(e);
  }
}

void parse_and_walk(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const models::WeightFile wf = models::WeightFile::parse(bytes, std::string(kLabel));
    walk(wf, data, size);
    const models::JsonValue& prov = wf.provenance_json();
    check(prov.is(models::JsonValue::Type::kObject));
    check(prov.find("kind") != nullptr && prov.find("kind")->string() == wf.kind());
    walk_json(prov, wf.provenance(), 0, wf.provenance().size(), 0);
    check_metadata(wf);
  } catch (const models::WeightFileError& e) {
    check_error(e);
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
