// candump/cansend text lines: parse and format, with precise errors.
#include <catch2/catch.hpp>

#include "cahsor/bridge/can/candump.hpp"

using namespace cahsor::bridge;

TEST_CASE("parse the forms candump and cansend use", "[candump]") {
  auto r = parse_candump_line("111#04B000000000012C");
  REQUIRE(r.ok());
  CHECK(r.line->frame ==
        CanFrame::standard(0x111, std::array<std::uint8_t, 8>{0x04, 0xB0, 0, 0, 0, 0, 0x01, 0x2C}));
  CHECK_FALSE(r.line->timestamp_s.has_value());

  r = parse_candump_line("(1.5) can0 111#04B0");
  REQUIRE(r.ok());
  CHECK(*r.line->timestamp_s == 1.5);
  CHECK(r.line->interface == "can0");
  CHECK(r.line->frame.dlc == 2);

  r = parse_candump_line("  (1700000000.123456)   vcan1   1FFFFFFF#0102  \r");
  REQUIRE(r.ok());
  CHECK(r.line->frame == CanFrame::extended(0x1FFFFFFF, std::array<std::uint8_t, 2>{1, 2}));

  r = parse_candump_line("00000123#");
  REQUIRE(r.ok());
  CHECK(r.line->frame.is_extended());  // 8 digits = extended even when the value is small
  CHECK(r.line->frame.dlc == 0);

  CHECK(parse_candump_line("123#R").line->frame == CanFrame::remote(0x123, 0));
  CHECK(parse_candump_line("123#R4").line->frame == CanFrame::remote(0x123, 4));
  CHECK(parse_candump_line("12345678#r8").line->frame == CanFrame::remote(0x12345678, 8, true));
  CHECK(parse_candump_line("5aa#11.22.33").line->frame ==
        CanFrame::standard(0x5AA, std::array<std::uint8_t, 3>{0x11, 0x22, 0x33}));
  CHECK(parse_candump_line("111#").line->frame == CanFrame::standard(0x111));
  // Error frames as candump prints them: 8 digits with the ERR flag.
  r = parse_candump_line("20000040#0000000000000000");
  REQUIRE(r.ok());
  CHECK(r.line->frame == error_frame_for(BusEvent::kBusOff));
}

TEST_CASE("precise errors with column", "[candump]") {
  struct C {
    const char* in;
    std::size_t col;
    const char* msg;
  };
  const C cases[] = {
      {"", 0, "empty line"},
      {"   ", 3, "empty line"},
      {"111", 0, "no '#' between id and data"},
      {"11#00", 0, "id '11' must have 3 (standard) or 8 (extended) hex digits"},
      {"1111#00", 0, "id '1111' must have 3 (standard) or 8 (extended) hex digits"},
      {"1G1#00", 1, "id: 'G' is not a hex digit"},
      {"800#00", 0, "standard id '800' > 7FF"},
      {"40000000#00", 0, "extended id '40000000' > 1FFFFFFF"},
      {"111#0", 4, "data byte 0: odd number of hex digits"},
      {"111#00Z1", 6, "data byte 1: 'Z' is not a hex digit"},
      {"111#0Z", 5, "data byte 0: 'Z' is not a hex digit"},
      {"111#000102030405060708", 20, "more than 8 data bytes"},
      {"111##1122", 4, "CAN FD frames are not supported"},
      {"111#R9", 5, "RTR length must be one digit 0..8"},
      {"111#R12", 5, "RTR length must be one digit 0..8"},
      {"111#0011_3", 8, "the '_' len8_dlc suffix is not supported"},
      {"20000040#R", 9, "an error frame cannot be RTR"},
      {"(1.5 can0 111#00", 0, "timestamp '(' without ')'"},
      {"(x) can0 111#00", 1, "timestamp 'x' is not a number"},
      {"(1.5)can0 111#00", 5, "expected ' ' after timestamp"},
      {"(1.5) can0", 6, "expected 'IFACE FRAME' after timestamp"},
      {"111#00 11", 6, "unexpected space inside the frame"},
      {"can0  111   [2]  00 11", 0, "no '#' between id and data"},
  };
  for (const C& c : cases) {
    const auto r = parse_candump_line(c.in);
    INFO("input: '" << c.in << "' -> " << r.error << " @" << r.error_column);
    CHECK_FALSE(r.ok());
    CHECK(r.error == c.msg);
    CHECK(r.error_column == c.col);
  }
  CHECK(parse_candump_line(std::string_view("111#\x01", 5)).error ==
        "data byte 0: 0x01 is not a hex digit");
}

TEST_CASE("format is what cansend accepts, and round-trips", "[candump]") {
  CHECK(format_candump(CanFrame::standard(0x1)) == "001#");
  CHECK(format_candump(CanFrame::extended(0x1)) == "00000001#");
  CHECK(format_candump(CanFrame::remote(0x123, 0)) == "123#R");
  CHECK(format_candump(CanFrame::remote(0x123, 5)) == "123#R5");
  CHECK(format_candump(error_frame_for(BusEvent::kErrorPassive)) == "20000004#0030000000000000");
  CHECK(format_candump_log(CanFrame::standard(0x111, std::array<std::uint8_t, 1>{0xAB}), 1.5,
                           "can0") == "(1.500000) can0 111#AB");
  // Every DLC, standard/extended/RTR/error: format -> parse gives the same frame.
  for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) {
    std::array<std::uint8_t, 8> d{};
    for (std::uint8_t i = 0; i < 8; ++i) {
      d[i] = static_cast<std::uint8_t>(0x11 * i + dlc);
    }
    const CanFrame frames[] = {
        CanFrame::standard(0x7FF, std::span<const std::uint8_t>(d.data(), dlc)),
        CanFrame::extended(0x1FFFFFFF, std::span<const std::uint8_t>(d.data(), dlc)),
        CanFrame::remote(0x100, dlc), CanFrame::remote(0x100, dlc, true),
        CanFrame::error(kCanErrCrtl | kCanErrProt, d)};
    for (const CanFrame& f : frames) {
      const auto r = parse_candump_line(format_candump(f));
      INFO(format_candump(f));
      REQUIRE(r.ok());
      CHECK(r.line->frame == f);
    }
  }
}
