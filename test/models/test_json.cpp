// The provenance JSON reader (models/FORMAT.md §1.5): what it accepts, what it refuses and
// where it says the fault is.
#include <catch2/catch.hpp>

#include <string>

#include "cahsor/models/json.hpp"

using namespace cahsor::models;
using Catch::Matchers::Contains;
using Type = JsonValue::Type;

namespace {
// The offset and message of the error parsing `text` throws; offset npos when it parses.
std::pair<std::size_t, std::string> error_of(const std::string& text) {
  try {
    (void)parse_json(text);
  } catch (const JsonError& e) {
    return {e.offset(), e.what()};
  }
  return {std::string::npos, ""};
}
}  // namespace

TEST_CASE("json: values, nesting, offsets", "[json]") {
  const std::string text =
      R"( {"a": [1, -2.5e3, 0, true, false, null], "b": {"c": "x\"\\\/\b\f\n\r\t\u00e9\ud83d\ude00"},)"
      R"( "d": "ünï", "e": {}, "f": []} )";
  const JsonValue v = parse_json(text);
  REQUIRE(v.is(Type::kObject));
  REQUIRE(v.keys() == std::vector<std::string>{"a", "b", "d", "e", "f"});
  REQUIRE(v.offset() == 1);
  REQUIRE(v.end() == text.size() - 1);
  const JsonValue& a = *v.find("a");
  REQUIRE(a.items().size() == 6);
  REQUIRE(a.items()[0].number() == 1.0);
  REQUIRE(a.items()[1].number() == -2500.0);
  REQUIRE(a.items()[3].is(Type::kBool));
  REQUIRE(a.items()[3].boolean());
  REQUIRE_FALSE(a.items()[4].boolean());
  REQUIRE(a.items()[5].is(Type::kNull));
  REQUIRE(text.substr(a.offset(), a.end() - a.offset()) == "[1, -2.5e3, 0, true, false, null]");
  REQUIRE(v.find("b")->find("c")->string() == "x\"\\/\b\f\n\r\t\xC3\xA9\xF0\x9F\x98\x80");
  REQUIRE(v.find("d")->string() == "ünï");
  REQUIRE(v.find("e")->keys().empty());
  REQUIRE(v.find("f")->items().empty());
  REQUIRE(v.find("zz") == nullptr);
  REQUIRE(a.find("a") == nullptr);  // not an object
}

TEST_CASE("json: refuses what RFC 8259 does not allow, naming the offset", "[json]") {
  struct Case {
    std::string text;
    std::size_t offset;
    const char* what;
  };
  const Case cases[] = {
      {"", 0, "unexpected end"},
      {"{\"a\": 1,}", 8, "string key"},
      {"[1, 2,]", 6, "invalid value"},
      {"{\"a\": 1, \"a\": 2}", 9, "duplicate key"},
      {"{\"a\" 1}", 5, "':'"},
      {"[01]", 2, "leading zero"},
      {"[1.]", 3, "decimal point"},
      {"[1e]", 3, "exponent"},
      {"[NaN]", 1, "invalid value"},
      {"[Infinity]", 1, "invalid value"},
      {"[1e400]", 1, "range"},
      {"[tru]", 1, "literal"},
      {"\"abc", 4, "unterminated"},
      {"\"a\tb\"", 2, "control character"},
      {"\"\\x\"", 2, "invalid escape"},
      {"\"\\ud800\"", 7, "surrogate"},
      {"\"\\udc00\"", 7, "lone low surrogate"},
      {"\"\xC3", 1, "truncated UTF-8"},
      {"\"\xC3\"", 1, "continuation"},
      {"\"\xC0\xAF\"", 1, "lead byte"},
      {"\"\xE0\x80\xAF\"", 1, "overlong"},
      {"\"\xED\xA0\x80\"", 1, "surrogate"},
      {"\"\xF4\x90\x80\x80\"", 1, "U+10FFFF"},
      {"\"\xE2\x28\xA1\"", 1, "continuation"},
      {"{} x", 3, "after the JSON value"},
      {"// c\n{}", 0, "invalid value"},
  };
  for (const Case& c : cases) {
    const auto [offset, what] = error_of(c.text);
    INFO("text: " << c.text << " -> " << what << " at " << offset);
    REQUIRE(offset == c.offset);
    REQUIRE_THAT(what, Contains(c.what));
  }
}

TEST_CASE("json: nesting is bounded (no stack overflow on hostile input)", "[json]") {
  std::string ok(kJsonMaxDepth, '['), deep(kJsonMaxDepth + 1, '[');
  ok += std::string(kJsonMaxDepth, ']');
  deep += std::string(kJsonMaxDepth + 1, ']');
  REQUIRE_NOTHROW(parse_json(ok));
  const auto [offset, what] = error_of(deep);
  REQUIRE(offset == static_cast<std::size_t>(kJsonMaxDepth));
  REQUIRE_THAT(what, Contains("nested deeper"));
  REQUIRE_THAT(error_of(std::string(100000, '[')).second, Contains("nested deeper"));
}
