#include "core/json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace sel::json {
namespace {

Error parse_error(std::string_view text) {
  try {
    parse(text);
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "no error for: " << text;
  return Error({0, 0}, "");
}

TEST(Json, ParsesEveryTypeWithPositions) {
  const Value v = parse("{\n  \"a\": [1, -2.5e3, true, false, null],\n  \"b\": \"x\"\n}");
  ASSERT_TRUE(v.is(Type::Object));
  EXPECT_EQ(v.pos.line, 1);
  EXPECT_EQ(v.pos.col, 1);
  ASSERT_EQ(v.members.size(), 2u);
  EXPECT_EQ(v.members[0].key, "a");
  EXPECT_EQ(v.members[0].key_pos.line, 2);
  EXPECT_EQ(v.members[0].key_pos.col, 3);
  const auto& a = v.find("a")->as_array();
  ASSERT_EQ(a.size(), 5u);
  EXPECT_EQ(a[0].number, 1.0);
  EXPECT_EQ(a[1].number, -2500.0);
  EXPECT_EQ(a[1].pos.line, 2);
  EXPECT_EQ(a[1].pos.col, 12);
  EXPECT_TRUE(a[2].as_bool());
  EXPECT_FALSE(a[3].as_bool());
  EXPECT_TRUE(a[4].is(Type::Null));
  const Value* b = v.find("b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->as_string(), "x");
  EXPECT_EQ(b->pos.line, 3);
  EXPECT_EQ(b->pos.col, 8);
  EXPECT_EQ(v.find("c"), nullptr);
}

TEST(Json, ColumnsCountCodePointsNotBytes) {
  // "é" is two bytes in UTF-8; an editor shows it as one column.
  const Value v = parse("[\"\xC3\xA9\xC3\xA9\", 7]");
  EXPECT_EQ(v.array[0].string, "\xC3\xA9\xC3\xA9");
  EXPECT_EQ(v.array[1].pos.col, 8);
}

TEST(Json, EscapesAndSurrogatePairs) {
  const Value v = parse(R"(["\"\\\/\b\f\n\r\t", "\u00e9\u20AC", "\ud83d\ude00"])");
  EXPECT_EQ(v.array[0].string, "\"\\/\b\f\n\r\t");
  EXPECT_EQ(v.array[1].string, "\xC3\xA9\xE2\x82\xAC");      // é €
  EXPECT_EQ(v.array[2].string, "\xF0\x9F\x98\x80");          // U+1F600
}

TEST(Json, NumbersFollowTheGrammar) {
  EXPECT_EQ(parse("0").number, 0.0);
  EXPECT_TRUE(std::signbit(parse("-0").number));
  EXPECT_EQ(parse("1.5E+2").number, 150.0);
  EXPECT_EQ(parse("123456789012").number, 123456789012.0);
  EXPECT_EQ(parse("1e-999").number, 0.0);  // underflow is representable as zero
  EXPECT_EQ(parse("0.0000000000000000000000000000000000000000000000000000000000000001e-300").number, 0.0);
  EXPECT_EQ(parse("1.7976931348623157e308").number, 1.7976931348623157e308);
}

TEST(Json, NestingLimit) {
  const auto nested = [](int n) { return std::string(size_t(n), '[') + std::string(size_t(n), ']'); };
  EXPECT_NO_THROW(parse(nested(kMaxDepth)));
  const Error e = parse_error(nested(kMaxDepth + 1));
  EXPECT_NE(e.message.find("nesting"), std::string::npos);
  EXPECT_EQ(e.pos.col, kMaxDepth + 1);
}

TEST(Json, ByteOrderMarkIsSkipped) { EXPECT_EQ(parse("\xEF\xBB\xBF[1]").array.size(), 1u); }

struct BadCase {
  const char* text;
  int line, col;
  const char* substring;
};

TEST(Json, ErrorsCarryPositions) {
  const BadCase cases[] = {
      {"", 1, 1, "expected a value"},
      {"[1 2]", 1, 4, "expected ',' or ']'"},
      {"{\"a\" 1}", 1, 6, "expected ':'"},
      {"{\"a\": 1,}", 1, 9, "expected a string key"},
      {"[1,]", 1, 4, "expected a value"},
      {"{\n  \"a\": 1,\n  \"a\": 2\n}", 3, 3, "duplicate key \"a\" (first at line 2:3)"},
      {"[NaN]", 1, 2, "not a finite number"},
      {"[Infinity]", 1, 2, "not a finite number"},
      {"[1, -Infinity]", 1, 5, "not a finite number"},
      {"[1e999]", 1, 2, "out of range"},
      {"[-1e999]", 1, 2, "out of range"},
      {"[1] x", 1, 5, "after the end of the document"},
      {"[01]", 1, 2, "leading zeros"},
      {"[1.]", 1, 4, "expected a digit after '.'"},
      {"[.5]", 1, 2, "expected a value"},
      {"[+1]", 1, 2, "expected a value"},
      {"[1e]", 1, 4, "exponent"},
      {"[\"a\tb\"]", 1, 4, "control character"},
      {"[\"abc", 1, 6, "unterminated string"},
      {"[\"\\x\"]", 1, 4, "invalid escape"},
      {"[\"\\u12G4\"]", 1, 7, "hex digits"},
      {"[\"\\udc00\"]", 1, 5, "unpaired low surrogate"},
      {"[\"\\ud800x\"]", 1, 5, "high surrogate"},
      {"[\"\\ud800\\u0041\"]", 1, 5, "high surrogate"},
      {"[\"\xC3\"]", 1, 3, "invalid UTF-8"},
      {"[\"\xED\xA0\x80\"]", 1, 3, "invalid UTF-8"},  // an encoded surrogate
      {"[tru]", 1, 2, "unexpected word 'tru'"},
      {"{a: 1}", 1, 2, "expected a string key"},
      {"[1] // note", 1, 5, "comments are not allowed"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.text);
    const Error e = parse_error(c.text);
    EXPECT_EQ(e.pos.line, c.line);
    EXPECT_EQ(e.pos.col, c.col);
    EXPECT_NE(e.message.find(c.substring), std::string::npos) << e.message;
    EXPECT_EQ(std::string(e.what()),
              std::to_string(c.line) + ":" + std::to_string(c.col) + ": " + e.message);
  }
}

Error access_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "no error";
  return Error({0, 0}, "");
}

TEST(Json, TypedAccessReportsWhatWasFound) {
  const Value v = parse("{\"s\": \"1\", \"f\": 1.5, \"i\": 3, \"a\": [1, 2], \"big\": 1e300}");
  Error e = access_error([&] { v.find("s")->as_number(); });
  EXPECT_EQ(e.message, "expected a number, got a string");
  EXPECT_EQ(e.pos.col, 7);
  e = access_error([&] { v.find("f")->as_integer(); });
  EXPECT_EQ(e.message, "expected an integer, got 1.5");
  e = access_error([&] { v.find("big")->as_integer(); });
  EXPECT_NE(e.message.find("expected an integer"), std::string::npos);
  EXPECT_EQ(v.find("i")->as_integer(), 3);
  e = access_error([&] { v.find("a")->as_array(3); });
  EXPECT_EQ(e.message, "expected an array of 3 elements, got 2 elements");
  e = access_error([&] { v.find("i")->as_array(3); });
  EXPECT_EQ(e.message, "expected an array of 3 elements, got a number");
  e = access_error([&] { v.as_array(); });
  EXPECT_EQ(e.message, "expected an array, got an object");
  e = access_error([&] { v.find("i")->as_bool(); });
  EXPECT_EQ(e.message, "expected a boolean, got a number");
  e = access_error([&] { v.find("a")->as_object(); });
  EXPECT_EQ(e.message, "expected an object, got an array");
}

TEST(Json, CheckKeysNamesTheUnknownKeyAndListsTheAllowedOnes) {
  const Value v = parse("{\"colour\": 1,\n \"colr\": 2}");
  EXPECT_NO_THROW(v.check_keys({"colour", "colr"}, "material"));
  const Error e = access_error([&] { v.check_keys({"colour", "type"}, "material"); });
  EXPECT_EQ(e.message, "unknown key \"colr\" in material; allowed: colour, type");
  EXPECT_EQ(e.pos.line, 2);
  EXPECT_EQ(e.pos.col, 2);
}

}  // namespace
}  // namespace sel::json
