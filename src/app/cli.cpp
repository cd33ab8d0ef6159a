#include "app/cli.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>
#include <vector>

namespace sel::app {

namespace {

std::string quoted(std::string_view s) {
  std::string q = "\"";
  q += s;
  q += '"';
  return q;
}

const OptionSpec* find_spec(std::span<const OptionSpec> specs, std::string_view name) {
  for (const OptionSpec& s : specs)
    if (s.name == name) return &s;
  return nullptr;
}

// Whole-string parse: from_chars alone accepts "12abc" as 12.
template <class T>
bool parse_all(std::string_view text, T& out) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

constexpr size_t kHelpColumns = 80;

}  // namespace

std::optional<std::string> ParsedArgs::get(std::string_view name) const {
  auto it = values.find(name);
  if (it == values.end()) return std::nullopt;
  return it->second;
}

namespace {

// Levenshtein distance, one row at a time.
size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string did_you_mean(std::string_view given, std::span<const std::string_view> candidates) {
  const std::string_view* best = nullptr;
  size_t best_distance = 0;
  for (const std::string_view& c : candidates) {
    const size_t d = edit_distance(given, c);
    if (!best || d < best_distance) best = &c, best_distance = d;
  }
  const size_t letters = size_t(std::count_if(given.begin(), given.end(), [](char c) { return c != '-'; }));
  const size_t near_enough = std::max<size_t>(1, letters / 3);
  if (!best || best_distance == 0 || best_distance > near_enough) return {};
  return " (did you mean \"" + std::string(*best) + "\"?)";
}

ParsedArgs parse_args(std::span<const std::string> args, std::span<const OptionSpec> specs) {
  ParsedArgs parsed;
  bool options_done = false;  // after "--" everything is positional
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (options_done || a.size() < 2 || a[0] != '-') {
      parsed.positionals.push_back(a);
      continue;
    }
    if (a == "--") {
      options_done = true;
      continue;
    }
    if (a == "--help" || a == "-h") {
      parsed.help = true;
      continue;
    }
    if (a[1] != '-') throw UsageError("unknown option " + quoted(a) + " (options start with --)");

    std::string name = a;
    std::optional<std::string> inline_value;
    if (const size_t eq = a.find('='); eq != std::string::npos) {
      name = a.substr(0, eq);
      inline_value = a.substr(eq + 1);
    }
    const OptionSpec* spec = find_spec(specs, name);
    if (!spec) {
      std::vector<std::string_view> names;
      for (const OptionSpec& o : specs) names.push_back(o.name);
      throw UsageError("unknown option " + quoted(name) + did_you_mean(name, names) +
                       " (see --help)");
    }
    if (parsed.has(name)) throw UsageError(name + ": given more than once");

    if (spec->value_name.empty()) {
      if (inline_value) throw UsageError(name + ": takes no value, got " + quoted(*inline_value));
      parsed.values.emplace(name, std::string());
      continue;
    }
    if (inline_value) {
      parsed.values.emplace(name, *inline_value);
      continue;
    }
    if (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0)
      throw UsageError(name + ": missing value " + std::string(spec->value_name));
    parsed.values.emplace(name, args[++i]);
  }
  return parsed;
}

std::string format_options(std::span<const OptionSpec> specs) {
  size_t width = 0;
  for (const OptionSpec& s : specs)
    width = std::max(width, s.name.size() + (s.value_name.empty() ? 0 : s.value_name.size() + 1));
  std::string out;
  for (const OptionSpec& s : specs) {
    std::string left(s.name);
    if (!s.value_name.empty()) {
      left += ' ';
      left += s.value_name;
    }
    out += "  ";
    out += left;
    out.append(width - left.size() + 2, ' ');
    // Wrap long help at spaces so --help reads in an 80-column terminal.
    const size_t indent = width + 4;
    size_t column = indent;
    std::string_view rest = s.help;
    while (!rest.empty()) {
      const size_t space = rest.find(' ');
      const std::string_view word = rest.substr(0, space);
      if (column > indent && column + 1 + word.size() > kHelpColumns) {
        out += '\n';
        out.append(indent, ' ');
        column = indent;
      } else if (column > indent) {
        out += ' ';
        ++column;
      }
      out += word;
      column += word.size();
      rest = space == std::string_view::npos ? std::string_view() : rest.substr(space + 1);
    }
    out += '\n';
  }
  return out;
}

int64_t parse_integer(std::string_view option, std::string_view text, int64_t lo, int64_t hi) {
  int64_t v = 0;
  if (!parse_all(text, v) || v < lo || v > hi)
    throw UsageError(std::string(option) + ": expected an integer from " + std::to_string(lo) +
                     " to " + std::to_string(hi) + ", got " + quoted(text));
  return v;
}

namespace {

std::string shortest(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// A finite number parsed from all of `text` (from_chars accepts "nan" and "inf"; isfinite
// keeps them out), or nothing.
std::optional<double> finite_number(std::string_view text) {
  double v = 0;
  if (!parse_all(text, v) || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

double parse_number_open(std::string_view option, std::string_view text, double lo, double hi) {
  const std::optional<double> v = finite_number(text);
  if (!v || !(*v > lo) || !(*v < hi))
    throw UsageError(std::string(option) + ": expected a number greater than " + shortest(lo) +
                     " and less than " + shortest(hi) + ", got " + quoted(text));
  return *v;
}

double parse_number_from(std::string_view option, std::string_view text, double lo, double hi) {
  const std::optional<double> v = finite_number(text);
  if (!v || !(*v >= lo) || !(*v < hi))
    throw UsageError(std::string(option) + ": expected a number from " + shortest(lo) +
                     " to less than " + shortest(hi) + ", got " + quoted(text));
  return *v;
}

vec3 parse_vec3(std::string_view option, std::string_view text) {
  vec3 v{0.f};
  std::string_view rest = text;
  for (int k = 0; k < 3; ++k) {
    const size_t comma = rest.find(',');
    const std::string_view part = k < 2 ? rest.substr(0, comma) : rest;
    float x = 0;
    if ((k < 2 && comma == std::string_view::npos) || !parse_all(part, x) || !std::isfinite(x))
      throw UsageError(std::string(option) + ": expected three numbers X,Y,Z, got " + quoted(text));
    v[k] = x;
    if (k < 2) rest = rest.substr(comma + 1);
  }
  return v;
}

FrameRange parse_frame_range(std::string_view option, std::string_view text) {
  // Frame numbers beyond 2^30 cannot be in any scene (the format allows 10^6 frames); the bound
  // keeps count() from overflowing.
  constexpr int kMaxFrame = 1 << 30;
  auto fail = [&](const char* why) -> FrameRange {
    throw UsageError(std::string(option) + ": expected FIRST-LAST" + why + ", got " + quoted(text));
  };
  const size_t dash = text.find('-');
  int a = 0, b = 0;
  if (dash == std::string_view::npos) {
    if (!parse_all(text, a) || a < 0 || a > kMaxFrame) return fail(" (frame numbers >= 0)");
    return {a, a};
  }
  if (!parse_all(text.substr(0, dash), a) || !parse_all(text.substr(dash + 1), b) || a < 0 ||
      b < 0 || a > kMaxFrame || b > kMaxFrame)
    return fail(" (frame numbers >= 0)");
  if (a > b) return fail(" with FIRST <= LAST");
  return {a, b};
}

}  // namespace sel::app
