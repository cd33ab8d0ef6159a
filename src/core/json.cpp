#include "core/json.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

namespace sel::json {

Error::Error(Pos p, std::string m)
    : std::runtime_error(std::to_string(p.line) + ":" + std::to_string(p.col) + ": " + m),
      pos(p),
      message(std::move(m)) {}

const char* type_name(Type t) {
  switch (t) {
    case Type::Null: return "null";
    case Type::Bool: return "a boolean";
    case Type::Number: return "a number";
    case Type::String: return "a string";
    case Type::Array: return "an array";
    case Type::Object: return "an object";
  }
  return "?";
}

namespace {

[[noreturn]] void type_error(const Value& v, Type want) {
  v.fail(std::string("expected ") + type_name(want) + ", got " + type_name(v.type));
}

class Parser {
 public:
  explicit Parser(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {
    if (text.substr(0, 3) == "\xEF\xBB\xBF") p_ += 3;
  }

  Value document() {
    Value v = value(0);
    skip_space();
    if (p_ != end_) fail("unexpected " + describe() + " after the end of the document");
    return v;
  }

 private:
  const char* p_;
  const char* end_;
  Pos pos_;

  [[noreturn]] void fail(std::string m) const { throw Error(pos_, std::move(m)); }

  int peek() const { return p_ < end_ ? static_cast<unsigned char>(*p_) : -1; }

  void advance() {
    const unsigned char c = static_cast<unsigned char>(*p_++);
    if (c == '\n') {
      ++pos_.line;
      pos_.col = 1;
    } else if ((c & 0xC0) != 0x80) {  // continuation bytes belong to the previous column
      ++pos_.col;
    }
  }

  std::string describe() const {
    const int c = peek();
    if (c < 0) return "end of input";
    if (c < 0x20 || c >= 0x7F) {
      static const char* kHex = "0123456789abcdef";
      return std::string("byte 0x") + kHex[c >> 4] + kHex[c & 15];
    }
    return std::string("'") + char(c) + "'";
  }

  void skip_space() {
    while (p_ < end_) {
      const char c = *p_;
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        advance();
      } else if (c == '/' && p_ + 1 < end_ && (p_[1] == '/' || p_[1] == '*')) {
        fail("comments are not allowed in JSON");
      } else {
        return;
      }
    }
  }

  void expect(char c) {
    if (peek() != static_cast<unsigned char>(c))
      fail(std::string("expected '") + c + "', got " + describe());
    advance();
  }

  Value value(int depth) {
    skip_space();
    if (depth >= kMaxDepth) fail("nesting deeper than " + std::to_string(kMaxDepth) + " levels");
    Value v;
    v.pos = pos_;
    const int c = peek();
    switch (c) {
      case '{': object(v, depth); break;
      case '[': array(v, depth); break;
      case '"':
        v.type = Type::String;
        v.string = string();
        break;
      default:
        if (c == '-' || (c >= '0' && c <= '9')) {
          v.type = Type::Number;
          v.number = number();
        } else if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) {
          word(v);
        } else {
          fail("expected a value, got " + describe());
        }
    }
    return v;
  }

  void word(Value& v) {
    const char* start = p_;
    while (p_ < end_ && std::isalnum(static_cast<unsigned char>(*p_))) ++p_;
    const std::string_view w(start, size_t(p_ - start));
    p_ = start;  // rewind so that advance() keeps the column right
    if (w == "true" || w == "false") {
      v.type = Type::Bool;
      v.boolean = w == "true";
    } else if (w == "null") {
      v.type = Type::Null;
    } else if (is_non_finite_word(w)) {
      fail("not a finite number: " + std::string(w) + " (JSON has no NaN or Infinity)");
    } else {
      fail("unexpected word '" + std::string(w) + "' (strings need double quotes)");
    }
    for (size_t i = 0; i < w.size(); ++i) advance();
  }

  static bool is_non_finite_word(std::string_view w) {
    std::string lower(w);
    std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
    return lower == "nan" || lower == "inf" || lower == "infinity";
  }

  void object(Value& v, int depth) {
    v.type = Type::Object;
    advance();  // '{'
    skip_space();
    if (peek() == '}') {
      advance();
      return;
    }
    for (;;) {
      skip_space();
      if (peek() != '"') fail("expected a string key, got " + describe());
      Member m;
      m.key_pos = pos_;
      m.key = string();
      skip_space();
      expect(':');
      m.value = value(depth + 1);
      v.members.push_back(std::move(m));
      skip_space();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == '}') {
        advance();
        break;
      }
      fail("expected ',' or '}' in object, got " + describe());
    }
    check_duplicates(v.members);
  }

  static void check_duplicates(const std::vector<Member>& members) {
    // Sorting indices keeps large objects O(n log n); reporting the later occurrence points at
    // the key that most likely was added by mistake.
    std::vector<uint32_t> order(members.size());
    for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](uint32_t a, uint32_t b) { return members[a].key < members[b].key; });
    for (size_t i = 1; i < order.size(); ++i) {
      const Member& first = members[order[i - 1]];
      const Member& again = members[order[i]];
      if (first.key == again.key)
        throw Error(again.key_pos, "duplicate key \"" + again.key + "\" (first at line " +
                                       std::to_string(first.key_pos.line) + ":" +
                                       std::to_string(first.key_pos.col) + ")");
    }
  }

  void array(Value& v, int depth) {
    v.type = Type::Array;
    advance();  // '['
    skip_space();
    if (peek() == ']') {
      advance();
      return;
    }
    for (;;) {
      v.array.push_back(value(depth + 1));
      skip_space();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == ']') {
        advance();
        break;
      }
      fail("expected ',' or ']' in array, got " + describe());
    }
  }

  double number() {
    const char* start = p_;
    const Pos start_pos = pos_;
    auto digits = [&] {
      const char* d = p_;
      while (p_ < end_ && *p_ >= '0' && *p_ <= '9') advance();
      return size_t(p_ - d);
    };
    if (peek() == '-') {
      advance();
      if (peek() == 'I' || peek() == 'i' || peek() == 'N' || peek() == 'n') {
        pos_ = start_pos;
        fail("not a finite number: -Infinity (JSON has no NaN or Infinity)");
      }
    }
    const char* int_start = p_;
    const size_t int_digits = digits();
    if (int_digits == 0) fail("expected a digit, got " + describe());
    if (int_digits > 1 && *int_start == '0') {
      pos_ = start_pos;
      fail("numbers must not have leading zeros");
    }
    if (peek() == '.') {
      advance();
      if (digits() == 0) fail("expected a digit after '.', got " + describe());
    }
    long exponent = 0;
    if (peek() == 'e' || peek() == 'E') {
      advance();
      const bool negative = peek() == '-';
      if (peek() == '+' || peek() == '-') advance();
      const char* e = p_;
      if (digits() == 0) fail("expected a digit in the exponent, got " + describe());
      for (const char* q = e; q < p_ && exponent < 100000; ++q) exponent = exponent * 10 + (*q - '0');
      if (negative) exponent = -exponent;
    }
    double out = 0.0;
    const auto [ptr, ec] = std::from_chars(start, p_, out);
    if (ec == std::errc::result_out_of_range) {
      // from_chars reports underflow and overflow alike; tell them apart by magnitude.
      if (decimal_magnitude(int_start, p_, exponent) > 0) {
        pos_ = start_pos;
        fail("number " + std::string(start, p_) + " is out of range (not a finite number)");
      }
      return 0.0;
    }
    if (ec != std::errc() || ptr != p_ || !std::isfinite(out)) {
      pos_ = start_pos;
      fail("invalid number " + std::string(start, p_));
    }
    return out;
  }

  // Decimal exponent of the leading significant digit of a syntactically valid number.
  static long decimal_magnitude(const char* digits, const char* end, long exponent) {
    long position = 0;  // relative to the decimal point
    bool seen_point = false;
    for (const char* q = digits; q < end && *q != 'e' && *q != 'E'; ++q) {
      if (*q == '.') {
        seen_point = true;
        continue;
      }
      if (*q != '0') {
        long int_count = 0;
        for (const char* r = q; r < end && *r >= '0' && *r <= '9'; ++r) ++int_count;
        return (seen_point ? position : int_count - 1) + exponent;
      }
      if (seen_point) --position;
    }
    return -1;  // all zeros
  }

  static int hex(int c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  }

  uint32_t hex4() {
    uint32_t u = 0;
    for (int i = 0; i < 4; ++i) {
      const int h = hex(peek());
      if (h < 0) fail("expected 4 hex digits after \\u, got " + describe());
      u = u * 16 + uint32_t(h);
      advance();
    }
    return u;
  }

  static void append_utf8(std::string& s, uint32_t cp) {
    if (cp < 0x80) {
      s += char(cp);
    } else if (cp < 0x800) {
      s += char(0xC0 | (cp >> 6));
      s += char(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      s += char(0xE0 | (cp >> 12));
      s += char(0x80 | ((cp >> 6) & 0x3F));
      s += char(0x80 | (cp & 0x3F));
    } else {
      s += char(0xF0 | (cp >> 18));
      s += char(0x80 | ((cp >> 12) & 0x3F));
      s += char(0x80 | ((cp >> 6) & 0x3F));
      s += char(0x80 | (cp & 0x3F));
    }
  }

  // Length of the valid UTF-8 sequence at p_, or 0.
  size_t utf8_length() const {
    const auto byte = [&](size_t i) {
      return p_ + i < end_ ? static_cast<unsigned char>(p_[i]) : 0u;
    };
    const unsigned c = byte(0);
    auto cont = [&](size_t i, unsigned lo = 0x80, unsigned hi = 0xBF) {
      return byte(i) >= lo && byte(i) <= hi;
    };
    if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
    if (c >= 0xE0 && c <= 0xEF) {
      const unsigned lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
      return cont(1, lo, hi) && cont(2) ? 3 : 0;
    }
    if (c >= 0xF0 && c <= 0xF4) {
      const unsigned lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
      return cont(1, lo, hi) && cont(2) && cont(3) ? 4 : 0;
    }
    return 0;
  }

  std::string string() {
    advance();  // opening quote
    std::string s;
    for (;;) {
      const int c = peek();
      if (c < 0) fail("unterminated string");
      if (c == '"') {
        advance();
        return s;
      }
      if (c < 0x20) fail("control character " + describe() + " in string (escape it)");
      if (c == '\\') {
        advance();
        escape(s);
      } else if (c < 0x80) {
        s += char(c);
        advance();
      } else {
        const size_t n = utf8_length();
        if (n == 0) fail("invalid UTF-8 in string");
        s.append(p_, n);
        for (size_t i = 0; i < n; ++i) advance();
      }
    }
  }

  void escape(std::string& s) {
    const int c = peek();
    const char* simple = nullptr;
    switch (c) {
      case '"': simple = "\""; break;
      case '\\': simple = "\\"; break;
      case '/': simple = "/"; break;
      case 'b': simple = "\b"; break;
      case 'f': simple = "\f"; break;
      case 'n': simple = "\n"; break;
      case 'r': simple = "\r"; break;
      case 't': simple = "\t"; break;
      case 'u': break;
      default: fail("invalid escape \\" + (c < 0 ? std::string() : std::string(1, char(c))));
    }
    advance();
    if (simple) {
      s += simple;
      return;
    }
    const Pos at = pos_;
    uint32_t cp = hex4();
    if (cp >= 0xDC00 && cp <= 0xDFFF) throw Error(at, "unpaired low surrogate in \\u escape");
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      if (peek() != '\\' || p_ + 1 >= end_ || p_[1] != 'u')
        throw Error(at, "high surrogate not followed by a low surrogate \\u escape");
      advance();
      advance();
      const uint32_t lo = hex4();
      if (lo < 0xDC00 || lo > 0xDFFF)
        throw Error(at, "high surrogate not followed by a low surrogate \\u escape");
      cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
    }
    append_utf8(s, cp);
  }
};

}  // namespace

const Value* Value::find(std::string_view key) const {
  for (const Member& m : members)
    if (m.key == key) return &m.value;
  return nullptr;
}

void Value::fail(std::string message) const { throw Error(pos, std::move(message)); }

bool Value::as_bool() const {
  if (type != Type::Bool) type_error(*this, Type::Bool);
  return boolean;
}

double Value::as_number() const {
  if (type != Type::Number) type_error(*this, Type::Number);
  return number;
}

int64_t Value::as_integer() const {
  constexpr double kMaxExact = 9007199254740992.0;  // 2^53: beyond it doubles skip integers
  if (type != Type::Number) fail(std::string("expected an integer, got ") + type_name(type));
  if (number != std::floor(number) || std::abs(number) > kMaxExact) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, number);
    fail("expected an integer, got " + std::string(buf, r.ptr));
  }
  return static_cast<int64_t>(number);
}

const std::string& Value::as_string() const {
  if (type != Type::String) type_error(*this, Type::String);
  return string;
}

const std::vector<Value>& Value::as_array() const {
  if (type != Type::Array) type_error(*this, Type::Array);
  return array;
}

const std::vector<Value>& Value::as_array(size_t size) const {
  if (type != Type::Array || array.size() != size)
    fail("expected an array of " + std::to_string(size) + " elements, got " +
         (type == Type::Array ? std::to_string(array.size()) + (array.size() == 1 ? " element" : " elements")
                              : type_name(type)));
  return array;
}

const Value& Value::as_object() const {
  if (type != Type::Object) type_error(*this, Type::Object);
  return *this;
}

void Value::check_keys(std::span<const std::string_view> allowed,
                       std::string_view what) const {
  as_object();
  for (const Member& m : members) {
    if (std::find(allowed.begin(), allowed.end(), m.key) != allowed.end()) continue;
    std::string list;
    for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    throw Error(m.key_pos, "unknown key \"" + m.key + "\" in " + std::string(what) +
                               "; allowed: " + list);
  }
}

Value parse(std::string_view text) { return Parser(text).document(); }

}  // namespace sel::json
