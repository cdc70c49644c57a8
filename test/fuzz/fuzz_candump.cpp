// libFuzzer: the candump/cansend line parser (text from files and the command line), followed by
// the Hunter decoder on whatever frame it yields. Checks: an error names a column inside the
// line; a parsed frame is valid(), formats back to text that parses to the same frame.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "cahsor/bridge/can/candump.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"

using namespace cahsor::bridge;

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const CandumpParseResult r = parse_candump_line(text);
  if (!r.ok()) {
    if (r.error.empty() || r.error_column > size) std::abort();
    return 0;
  }
  const CanFrame& f = r.line->frame;
  if (!f.valid()) std::abort();
  const std::string s = format_candump(f);
  const CandumpParseResult again = parse_candump_line(s);
  if (!again.ok() || !(again.line->frame == f)) std::abort();
  const hunter::DecodeResult d = hunter::HunterCodec::decode_frame(f);
  if (d.ok() != d.message.has_value()) std::abort();
  if (d.ok()) {
    // Decode -> encode keeps the id of every robot and host frame.
    const hunter::EncodeResult e = hunter::HunterCodec::encode(*d.message);
    if (e.frame.id() != f.id()) std::abort();
  }
  return 0;
}
