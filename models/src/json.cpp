#include "cahsor/models/json.hpp"

#include <charconv>
#include <cmath>
#include <system_error>
#include <utility>

namespace cahsor::models {

const JsonValue* JsonValue::find(std::string_view key) const {
  if (type_ != Type::kObject) return nullptr;
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    if (keys_[i] == key) return &items_[i];
  }
  return nullptr;
}

const char* JsonValue::type_name(Type t) {
  switch (t) {
    case Type::kNull:
      return "null";
    case Type::kBool:
      return "boolean";
    case Type::kNumber:
      return "number";
    case Type::kString:
      return "string";
    case Type::kArray:
      return "array";
    case Type::kObject:
      return "object";
  }
  return "?";
}

class JsonParser {
 public:
  explicit JsonParser(std::string_view s) : s_(s) {}

  JsonValue document() {
    skip_ws();
    JsonValue v = value(0);
    skip_ws();
    if (pos_ != s_.size()) fail("unexpected data after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw JsonError(pos_, what); }
  bool at_end() const { return pos_ >= s_.size(); }
  unsigned char peek() const { return static_cast<unsigned char>(s_[pos_]); }

  void skip_ws() {
    while (!at_end() && (peek() == ' ' || peek() == '\t' || peek() == '\n' || peek() == '\r'))
      ++pos_;
  }

  void expect_word(std::string_view w) {
    if (s_.substr(pos_, w.size()) != w) fail("invalid literal (want true, false or null)");
    pos_ += w.size();
  }

  JsonValue value(int depth) {
    if (at_end()) fail("unexpected end of the JSON text");
    JsonValue v;
    v.offset_ = pos_;
    switch (peek()) {
      case '{':
        object(v, depth + 1);
        break;
      case '[':
        array(v, depth + 1);
        break;
      case '"':
        v.type_ = JsonValue::Type::kString;
        v.string_ = string();
        break;
      case 't':
        expect_word("true");
        v.type_ = JsonValue::Type::kBool;
        v.bool_ = true;
        break;
      case 'f':
        expect_word("false");
        v.type_ = JsonValue::Type::kBool;
        break;
      case 'n':
        expect_word("null");
        break;
      default:
        v.type_ = JsonValue::Type::kNumber;
        v.number_ = number();
    }
    v.end_ = pos_;
    return v;
  }

  void nest(int depth) {
    if (depth > kJsonMaxDepth)
      fail("nested deeper than " + std::to_string(kJsonMaxDepth) + " levels");
  }

  void object(JsonValue& v, int depth) {
    nest(depth);
    v.type_ = JsonValue::Type::kObject;
    ++pos_;  // {
    skip_ws();
    if (!at_end() && peek() == '}') {
      ++pos_;
      return;
    }
    for (;;) {
      skip_ws();
      if (at_end() || peek() != '"') fail("expected a string key");
      const std::size_t key_at = pos_;
      std::string key = string();
      for (const auto& k : v.keys_) {
        if (k == key) throw JsonError(key_at, "duplicate key \"" + key + "\"");
      }
      skip_ws();
      if (at_end() || peek() != ':') fail("expected ':' after an object key");
      ++pos_;
      skip_ws();
      v.items_.push_back(value(depth));
      v.keys_.push_back(std::move(key));
      skip_ws();
      if (at_end()) fail("unexpected end inside an object");
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() == '}') {
        ++pos_;
        return;
      }
      fail("expected ',' or '}' in an object");
    }
  }

  void array(JsonValue& v, int depth) {
    nest(depth);
    v.type_ = JsonValue::Type::kArray;
    ++pos_;  // [
    skip_ws();
    if (!at_end() && peek() == ']') {
      ++pos_;
      return;
    }
    for (;;) {
      skip_ws();
      v.items_.push_back(value(depth));
      skip_ws();
      if (at_end()) fail("unexpected end inside an array");
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() == ']') {
        ++pos_;
        return;
      }
      fail("expected ',' or ']' in an array");
    }
  }

  static void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  std::uint32_t hex4() {
    if (s_.size() - pos_ < 4) fail("truncated \\u escape");
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      const unsigned char c = peek();
      v <<= 4;
      if (c >= '0' && c <= '9') {
        v |= c - '0';
      } else if (c >= 'a' && c <= 'f') {
        v |= c - 'a' + 10;
      } else if (c >= 'A' && c <= 'F') {
        v |= c - 'A' + 10;
      } else {
        fail("bad hex digit in a \\u escape");
      }
      ++pos_;
    }
    return v;
  }

  void escape(std::string& out) {
    ++pos_;  // backslash
    if (at_end()) fail("truncated escape");
    const unsigned char c = peek();
    ++pos_;
    switch (c) {
      case '"':
      case '\\':
      case '/':
        out += static_cast<char>(c);
        return;
      case 'b':
        out += '\b';
        return;
      case 'f':
        out += '\f';
        return;
      case 'n':
        out += '\n';
        return;
      case 'r':
        out += '\r';
        return;
      case 't':
        out += '\t';
        return;
      case 'u': {
        std::uint32_t cp = hex4();
        if (cp >= 0xDC00 && cp <= 0xDFFF) fail("lone low surrogate in a \\u escape");
        if (cp >= 0xD800 && cp <= 0xDBFF) {
          if (s_.substr(pos_, 2) != "\\u") fail("high surrogate without a low one");
          pos_ += 2;
          const std::uint32_t lo = hex4();
          if (lo < 0xDC00 || lo > 0xDFFF) fail("high surrogate without a low one");
          cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
        }
        append_utf8(out, cp);
        return;
      }
      default:
        --pos_;
        fail("invalid escape");
    }
  }

  // One UTF-8 sequence starting at pos_ (lead byte ≥ 0x80), copied to out; overlong forms,
  // surrogates and code points past U+10FFFF are refused.
  void utf8(std::string& out) {
    const unsigned char c = peek();
    int n = 0;
    std::uint32_t cp = 0, min = 0;
    if (c >= 0xC2 && c <= 0xDF) {
      n = 1, cp = c & 0x1F, min = 0x80;
    } else if (c >= 0xE0 && c <= 0xEF) {
      n = 2, cp = c & 0x0F, min = 0x800;
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 3, cp = c & 0x07, min = 0x10000;
    } else {
      fail("invalid UTF-8 lead byte");
    }
    if (s_.size() - pos_ <= static_cast<std::size_t>(n)) fail("truncated UTF-8 sequence");
    for (int i = 1; i <= n; ++i) {
      const auto b = static_cast<unsigned char>(s_[pos_ + static_cast<std::size_t>(i)]);
      if ((b & 0xC0) != 0x80) fail("invalid UTF-8 continuation byte");
      cp = (cp << 6) | (b & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
      fail("invalid UTF-8 sequence (overlong, surrogate or past U+10FFFF)");
    }
    out.append(s_.substr(pos_, static_cast<std::size_t>(n) + 1));
    pos_ += static_cast<std::size_t>(n) + 1;
  }

  std::string string() {
    ++pos_;  // opening quote
    std::string out;
    for (;;) {
      if (at_end()) fail("unterminated string");
      const unsigned char c = peek();
      if (c == '"') {
        ++pos_;
        return out;
      }
      if (c == '\\') {
        escape(out);
      } else if (c < 0x20) {
        fail("control character in a string");
      } else if (c >= 0x80) {
        utf8(out);
      } else {
        out += static_cast<char>(c);
        ++pos_;
      }
    }
  }

  bool digit() const { return !at_end() && peek() >= '0' && peek() <= '9'; }

  double number() {
    const std::size_t start = pos_;
    if (!at_end() && peek() == '-') ++pos_;
    if (!digit()) fail("invalid value (not a number, string, object, array or literal)");
    if (peek() == '0') {
      ++pos_;
      if (digit()) fail("leading zero in a number");
    } else {
      while (digit())
        ++pos_;
    }
    if (!at_end() && peek() == '.') {
      ++pos_;
      if (!digit()) fail("digit expected after the decimal point");
      while (digit())
        ++pos_;
    }
    if (!at_end() && (peek() == 'e' || peek() == 'E')) {
      ++pos_;
      if (!at_end() && (peek() == '+' || peek() == '-')) ++pos_;
      if (!digit()) fail("digit expected in the exponent");
      while (digit())
        ++pos_;
    }
    double v = 0.0;
    const char* first = s_.data() + start;
    const auto [end, ec] = std::from_chars(first, s_.data() + pos_, v);
    // Past the range of a double either way (from_chars leaves v alone then): refused, not
    // silently turned into 0 or infinity.
    if (ec != std::errc() || end != s_.data() + pos_ || !std::isfinite(v)) {
      throw JsonError(start, "number out of the range of a double");
    }
    return v;
  }

  std::string_view s_;
  std::size_t pos_ = 0;
};

JsonValue parse_json(std::string_view text) {
  return JsonParser(text).document();
}

}  // namespace cahsor::models
