// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Minimal JSON reader and number formatting for the evaluation's result files (enough for the
/// files the evaluation writes itself: objects, arrays, numbers, strings, true/false/null).
/// Numbers are written with 17 significant digits so that a value read back is bit-identical;
/// non-finite numbers are written as null and read back as NaN.

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace coconav::eval {

/// Exact text for a double ("null" when not finite).
inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// JSON string literal with the required escapes.
inline std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

/// A parsed JSON value. Objects keep their key order.
struct JsonValue {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string text;  ///< string value, and the raw number text (for exact integers)
  std::vector<JsonValue> items;
  std::vector<std::pair<std::string, JsonValue>> members;

  bool is_null() const noexcept { return type == Type::kNull; }
  /// Member `key` or nullptr.
  const JsonValue* find(const std::string& key) const noexcept {
    for (const auto& m : members)
      if (m.first == key) return &m.second;
    return nullptr;
  }
  /// Member `key`; @throws std::runtime_error when absent.
  const JsonValue& at(const std::string& key) const {
    const JsonValue* v = find(key);
    if (!v) throw std::runtime_error("JSON: missing key '" + key + "'");
    return *v;
  }
  /// Number (NaN for null).
  double as_double() const {
    if (type == Type::kNull) return std::numeric_limits<double>::quiet_NaN();
    if (type == Type::kBool) return boolean ? 1.0 : 0.0;
    if (type != Type::kNumber) throw std::runtime_error("JSON: expected a number");
    return number;
  }
  std::int64_t as_int() const {
    if (type != Type::kNumber) throw std::runtime_error("JSON: expected an integer");
    return std::strtoll(text.c_str(), nullptr, 10);
  }
  std::uint64_t as_uint() const {
    if (type != Type::kNumber) throw std::runtime_error("JSON: expected an integer");
    return std::strtoull(text.c_str(), nullptr, 10);
  }
  bool as_bool() const {
    if (type != Type::kBool) throw std::runtime_error("JSON: expected a boolean");
    return boolean;
  }
  const std::string& as_string() const {
    if (type != Type::kString) throw std::runtime_error("JSON: expected a string");
    return text;
  }
};

namespace detail {

class JsonParser {
 public:
  explicit JsonParser(const std::string& s) : s_(s) {}

  JsonValue parse() {
    JsonValue v = value();
    ws();
    if (i_ != s_.size()) fail("trailing characters");
    return v;
  }

 private:
  [[noreturn]] void fail(const char* why) const {
    throw std::runtime_error(std::string("JSON parse error at offset ") + std::to_string(i_) +
                             ": " + why);
  }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r'))
      ++i_;
  }
  bool consume(const char* lit) {
    std::size_t n = 0;
    while (lit[n]) ++n;
    if (s_.compare(i_, n, lit) == 0) {
      i_ += n;
      return true;
    }
    return false;
  }
  JsonValue value() {
    ws();
    if (i_ >= s_.size()) fail("unexpected end");
    JsonValue v;
    const char c = s_[i_];
    if (c == '{') {
      v.type = JsonValue::Type::kObject;
      ++i_;
      ws();
      if (i_ < s_.size() && s_[i_] == '}') return ++i_, v;
      for (;;) {
        ws();
        std::string key = string_body();
        ws();
        if (i_ >= s_.size() || s_[i_] != ':') fail("expected ':'");
        ++i_;
        v.members.emplace_back(std::move(key), value());
        ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == '}') return ++i_, v;
        fail("expected ',' or '}'");
      }
    }
    if (c == '[') {
      v.type = JsonValue::Type::kArray;
      ++i_;
      ws();
      if (i_ < s_.size() && s_[i_] == ']') return ++i_, v;
      for (;;) {
        v.items.push_back(value());
        ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == ']') return ++i_, v;
        fail("expected ',' or ']'");
      }
    }
    if (c == '"') {
      v.type = JsonValue::Type::kString;
      v.text = string_body();
      return v;
    }
    if (consume("true")) {
      v.type = JsonValue::Type::kBool;
      v.boolean = true;
      return v;
    }
    if (consume("false")) {
      v.type = JsonValue::Type::kBool;
      return v;
    }
    if (consume("null")) return v;
    const std::size_t start = i_;
    while (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) || s_[i_] == '-' ||
                              s_[i_] == '+' || s_[i_] == '.' || s_[i_] == 'e' || s_[i_] == 'E'))
      ++i_;
    if (start == i_) fail("unexpected character");
    v.type = JsonValue::Type::kNumber;
    v.text = s_.substr(start, i_ - start);
    char* end = nullptr;
    v.number = std::strtod(v.text.c_str(), &end);
    if (end != v.text.c_str() + v.text.size()) fail("bad number");
    return v;
  }
  std::string string_body() {
    if (i_ >= s_.size() || s_[i_] != '"') fail("expected a string");
    ++i_;
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size()) fail("bad escape");
        const char e = s_[i_++];
        switch (e) {
          case 'n':
            out += '\n';
            break;
          case 't':
            out += '\t';
            break;
          case 'r':
            out += '\r';
            break;
          case 'b':
            out += '\b';
            break;
          case 'f':
            out += '\f';
            break;
          case 'u': {
            if (i_ + 4 > s_.size()) fail("bad \\u escape");
            const long code = std::strtol(s_.substr(i_, 4).c_str(), nullptr, 16);
            i_ += 4;
            out += static_cast<char>(code < 0x80 ? code : '?');
            break;
          }
          default:
            out += e;
        }
      } else {
        out += c;
      }
    }
    if (i_ >= s_.size()) fail("unterminated string");
    ++i_;
    return out;
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

}  // namespace detail

/// Parses a JSON document. @throws std::runtime_error with the offset on malformed input.
inline JsonValue parse_json(const std::string& text) { return detail::JsonParser(text).parse(); }

}  // namespace coconav::eval
