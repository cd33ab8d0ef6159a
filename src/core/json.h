// A small strict JSON (RFC 8259) parser that keeps the line and column of every value and every
// object key, so that the scene loader can point at the offending token. nlohmann::json and
// friends drop positions after parsing.
//
// Strict: no comments, no trailing commas, no NaN/Infinity, numbers must fit a finite double,
// duplicate keys are errors, nesting is limited to kMaxDepth.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace sel::json {

// 1-based; columns count code points, so they match what an editor shows (tabs count 1).
struct Pos {
  int line = 1;
  int col = 1;
};

// Every error carries the position it is about; what() is "line:col: message".
class Error : public std::runtime_error {
 public:
  Error(Pos pos, std::string message);
  Pos pos;
  std::string message;  // without the position
};

enum class Type : uint8_t { Null, Bool, Number, String, Array, Object };

const char* type_name(Type t);  // "a number", "an object", ... for messages

struct Member;

struct Value {
  Type type = Type::Null;
  Pos pos;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<Value> array;
  std::vector<Member> members;  // in file order

  bool is(Type t) const { return type == t; }
  // Member by key, or nullptr. Only for objects.
  const Value* find(std::string_view key) const;

  // Typed access; each throws Error at this value's position ("expected a number, got a string").
  bool as_bool() const;
  double as_number() const;
  int64_t as_integer() const;  // a number with no fractional part, within +-2^53
  const std::string& as_string() const;
  const std::vector<Value>& as_array() const;
  const std::vector<Value>& as_array(size_t size) const;  // exactly `size` elements
  const Value& as_object() const;                          // checks the type, returns *this

  // Throws at the first key not in `allowed`, listing the allowed ones; `what` names the object
  // in the message ("unknown key \"colr\" in material; allowed: type, colour, ...").
  void check_keys(std::span<const std::string_view> allowed, std::string_view what) const;
  void check_keys(std::initializer_list<std::string_view> allowed, std::string_view what) const {
    check_keys(std::span<const std::string_view>(allowed.begin(), allowed.size()), what);
  }

  [[noreturn]] void fail(std::string message) const;  // throws Error at pos
};

struct Member {
  std::string key;
  Pos key_pos;
  Value value;
};

constexpr int kMaxDepth = 256;

// Parses one JSON document (an optional UTF-8 byte order mark is skipped).
Value parse(std::string_view text);

}  // namespace sel::json
