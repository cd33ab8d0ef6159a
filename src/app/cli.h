// Command-line parsing for the selective subcommands: a table of options per command, and value
// parsers that turn every mistake into one line a user can act on. Hand-written because the
// whole need is ~200 lines and a library would bring its own message style.
//
// Accepted forms: `--name value`, `--name=value`, flags `--name`; `--help`/`-h` anywhere.
// A value may start with '-' (`--threads -1` is a range error, not a missing value); only a
// following `--option` counts as a missing value. Each option may be given once.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/math.h"

namespace sel::app {

// A mistake on the command line; what() is ready to print after "selective <cmd>: ".
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OptionSpec {
  std::string_view name;        // "--spp"
  std::string_view value_name;  // "N"; empty for a flag
  std::string_view help;        // meaning and default, one line
};

struct ParsedArgs {
  std::vector<std::string> positionals;
  bool help = false;

  bool has(std::string_view name) const { return values.find(name) != values.end(); }
  // The option's value, or nullopt when it was not given (flags have an empty value).
  std::optional<std::string> get(std::string_view name) const;

  std::map<std::string, std::string, std::less<>> values;
};

// Throws UsageError on an unknown option, a missing value or a repeated option.
ParsedArgs parse_args(std::span<const std::string> args, std::span<const OptionSpec> specs);

// " (did you mean \"--out\"?)" for the candidate nearest to `given` by edit distance, when it is
// near enough to be a slip (at most a third of its letters, and at least one, changed); "".
std::string did_you_mean(std::string_view given, std::span<const std::string_view> candidates);

// "  --spp N          samples per pixel ..." lines, aligned.
std::string format_options(std::span<const OptionSpec> specs);

// Value parsers; `option` names the option in messages, e.g.
//   --spp: expected an integer from 1 to 255, got "abc"
int64_t parse_integer(std::string_view option, std::string_view text, int64_t lo, int64_t hi);
// A finite number in the open interval (lo, hi).
double parse_number_open(std::string_view option, std::string_view text, double lo, double hi);
// A finite number from lo (included) to less than hi, e.g.
//   --smooth: expected a number from 0 to less than 1000, got "-1"
double parse_number_from(std::string_view option, std::string_view text, double lo, double hi);
// Three finite numbers "X,Y,Z".
vec3 parse_vec3(std::string_view option, std::string_view text);

struct FrameRange {
  int first = 0;
  int last = 0;  // inclusive
  int count() const { return last - first + 1; }
};
// "A-B" with 0 <= A <= B, or "A" meaning A-A.
FrameRange parse_frame_range(std::string_view option, std::string_view text);

}  // namespace sel::app
