// Option parsing and value parsers (app/cli.h): the messages are the user interface, so the
// tests check their text, not only that something was thrown.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "app/cli.h"

using namespace sel::app;

namespace {

constexpr OptionSpec kSpecs[] = {
    {"--spp", "N", "samples"},
    {"--out", "PATH", "output"},
    {"--threads", "N", "threads"},
    {"--quiet", "", "quiet"},
};

ParsedArgs parse(std::vector<std::string> args) { return parse_args(args, kSpecs); }

std::string usage_message(std::vector<std::string> args) {
  try {
    parse(std::move(args));
  } catch (const UsageError& e) {
    return e.what();
  }
  return "(no error)";
}

template <class F>
std::string message_of(F f) {
  try {
    f();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(Args, ParsesValuesFlagsAndPositionals) {
  const ParsedArgs a = parse({"scene.json", "--spp", "4", "--out=x/y.exr", "--quiet"});
  EXPECT_EQ(a.positionals, std::vector<std::string>{"scene.json"});
  EXPECT_EQ(a.get("--spp"), "4");
  EXPECT_EQ(a.get("--out"), "x/y.exr");
  EXPECT_TRUE(a.has("--quiet"));
  EXPECT_FALSE(a.has("--threads"));
  EXPECT_FALSE(a.get("--threads").has_value());
  EXPECT_FALSE(a.help);
  // A value may start with '-': the range check, not the parser, rejects it.
  EXPECT_EQ(parse({"--threads", "-1"}).get("--threads"), "-1");
  // After "--" everything is positional, even what looks like an option.
  EXPECT_EQ(parse({"--", "--spp"}).positionals, std::vector<std::string>{"--spp"});
  EXPECT_TRUE(parse({"a", "--help"}).help);
  EXPECT_TRUE(parse({"-h"}).help);
}

// A slip of a letter or two gets the nearest name; a word far from every name gets none.
TEST(Args, SuggestsTheNearestName) {
  const std::vector<std::string_view> names = {"--out", "--spp", "--max-spp", "--frames"};
  EXPECT_EQ(did_you_mean("--outt", names), " (did you mean \"--out\"?)");
  EXPECT_EQ(did_you_mean("--max-sp", names), " (did you mean \"--max-spp\"?)");
  EXPECT_EQ(did_you_mean("--frame", names), " (did you mean \"--frames\"?)");
  EXPECT_EQ(did_you_mean("--bogus", names), "");
  EXPECT_EQ(did_you_mean("--out", names), "");  // not a slip: the name itself
  const std::vector<std::string_view> commands = {"render", "info", "snapshot", "saliency"};
  EXPECT_EQ(did_you_mean("rendr", commands), " (did you mean \"render\"?)");
  EXPECT_EQ(did_you_mean("salency", commands), " (did you mean \"saliency\"?)");
  EXPECT_EQ(did_you_mean("zzz", commands), "");
}

TEST(Args, RejectsBadCommandLines) {
  EXPECT_EQ(usage_message({"--bogus"}), "unknown option \"--bogus\" (see --help)");
  EXPECT_EQ(usage_message({"--bogus=3"}), "unknown option \"--bogus\" (see --help)");
  EXPECT_EQ(usage_message({"-x"}), "unknown option \"-x\" (options start with --)");
  EXPECT_EQ(usage_message({"--spp"}), "--spp: missing value N");
  EXPECT_EQ(usage_message({"--spp", "--quiet"}), "--spp: missing value N");
  EXPECT_EQ(usage_message({"--spp", "1", "--spp", "2"}), "--spp: given more than once");
  EXPECT_EQ(usage_message({"--quiet=yes"}), "--quiet: takes no value, got \"yes\"");
}

TEST(Args, IntegerRanges) {
  EXPECT_EQ(parse_integer("--spp", "1", 1, 255), 1);
  EXPECT_EQ(parse_integer("--spp", "255", 1, 255), 255);
  const std::string expected = "--spp: expected an integer from 1 to 255, got ";
  for (const char* bad : {"0", "256", "abc", "", "1.5", "12abc", " 3", "+3", "0x10"})
    EXPECT_EQ(message_of([&] { parse_integer("--spp", bad, 1, 255); }),
              expected + "\"" + bad + "\"")
        << bad;
  // Values beyond 64 bits are out of range, not wrapped.
  EXPECT_THROW(parse_integer("--seed", "99999999999999999999", 0, 4294967295), UsageError);
}

TEST(Args, NumbersAndVectors) {
  EXPECT_DOUBLE_EQ(parse_number_open("--fov", "39.3", 0, 180), 39.3);
  for (const char* bad : {"0", "180", "nan", "inf", "-5", "x", "45deg"})
    EXPECT_THROW(parse_number_open("--fov", bad, 0, 180), UsageError) << bad;
  EXPECT_EQ(message_of([] { parse_number_open("--fov", "200", 0, 180); }),
            "--fov: expected a number greater than 0 and less than 180, got \"200\"");
  // From lo, included: the same message whether the value is just below lo or far below.
  EXPECT_EQ(parse_number_from("--smooth", "0", 0, 1000), 0.0);
  EXPECT_DOUBLE_EQ(parse_number_from("--smooth", "2.5", 0, 1000), 2.5);
  for (const char* bad : {"-0.5", "-1", "-7", "1000", "nan", "inf", "-inf", "", "1e400", "2px"})
    EXPECT_EQ(message_of([&] { parse_number_from("--smooth", bad, 0, 1000); }),
              std::string("--smooth: expected a number from 0 to less than 1000, got \"") + bad +
                  "\"")
        << bad;

  EXPECT_EQ(parse_vec3("--eye", "1,-2.5,3e2"), sel::vec3(1.f, -2.5f, 300.f));
  for (const char* bad : {"1,2", "1,2,3,4", "1,,3", "a,b,c", "1,2,nan", "", "1 2 3"})
    EXPECT_THROW(parse_vec3("--eye", bad), UsageError) << bad;
  EXPECT_EQ(message_of([] { parse_vec3("--eye", "1,2"); }),
            "--eye: expected three numbers X,Y,Z, got \"1,2\"");
}

TEST(Args, FrameRanges) {
  FrameRange r = parse_frame_range("--frames", "2-5");
  EXPECT_EQ(r.first, 2);
  EXPECT_EQ(r.last, 5);
  EXPECT_EQ(r.count(), 4);
  r = parse_frame_range("--frames", "7");
  EXPECT_EQ(r.first, 7);
  EXPECT_EQ(r.last, 7);
  EXPECT_EQ(message_of([] { parse_frame_range("--frames", "5-2"); }),
            "--frames: expected FIRST-LAST with FIRST <= LAST, got \"5-2\"");
  for (const char* bad : {"-3", "1-", "a-b", "1-2-3", "", "1..3"})
    EXPECT_THROW(parse_frame_range("--frames", bad), UsageError) << bad;
}

TEST(Args, HelpListsEveryOptionAligned) {
  const std::string help = format_options(kSpecs);
  // The widest left column ("--threads N") sets where every help text starts.
  EXPECT_NE(help.find("  --spp N      samples\n"), std::string::npos) << help;
  EXPECT_NE(help.find("  --quiet      quiet\n"), std::string::npos) << help;
  EXPECT_NE(help.find("  --out PATH   output\n"), std::string::npos) << help;
  EXPECT_NE(help.find("  --threads N  threads\n"), std::string::npos) << help;
}

TEST(Args, LongHelpWrapsAtEightyColumns) {
  const std::string text =
      "one two three four five six seven eight nine ten eleven twelve thirteen fourteen "
      "fifteen sixteen seventeen eighteen nineteen twenty";
  const OptionSpec specs[] = {{"--long", "X", text}};
  const std::string help = format_options(specs);
  std::string rejoined;
  size_t lines = 0;
  for (size_t start = 0; start < help.size();) {
    const size_t end = help.find('\n', start);
    const std::string line = help.substr(start, end - start);
    EXPECT_LE(line.size(), 80u) << line;
    // Continuation lines start under the first line's help text.
    if (lines > 0) {
      EXPECT_EQ(line.rfind(std::string(12, ' '), 0), 0u) << line;
      rejoined += ' ';
    }
    rejoined += line.substr(12);
    ++lines;
    start = end + 1;
  }
  EXPECT_GE(lines, 2u);
  EXPECT_EQ(rejoined, text);  // no word lost or split
}
