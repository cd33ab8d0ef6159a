#include "app/memory_limit.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "app/cli.h"

namespace sel::app {

uint64_t parse_memory_size(std::string_view option, std::string_view text) {
  const std::string bad = std::string(option) +
                          ": expected a size such as 4G, 512M or 1.5G (K, M, G, T: powers of "
                          "1024), got \"" + std::string(text) + "\"";
  size_t i = 0;
  while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.'))
    ++i;
  if (i == 0) throw UsageError(bad);
  const std::string number(text.substr(0, i));
  char* end = nullptr;
  const double value = std::strtod(number.c_str(), &end);
  if (end != number.c_str() + number.size() || !std::isfinite(value)) throw UsageError(bad);
  std::string unit(text.substr(i));
  for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
  double scale = 1;
  if (!unit.empty()) {
    const size_t k = std::string_view("KMGT").find(unit[0]);
    if (k == std::string_view::npos) {
      if (unit != "B") throw UsageError(bad);
    } else {
      scale = std::pow(1024.0, double(k + 1));
      const std::string rest = unit.substr(1);
      if (!rest.empty() && rest != "B" && rest != "IB") throw UsageError(bad);
    }
  }
  const double bytes = value * scale;
  if (bytes < 1 || bytes > 1e18)
    throw UsageError(std::string(option) + ": expected a size from 1 byte to 888P, got \"" +
                     std::string(text) + "\"");
  return uint64_t(bytes);
}

namespace {

std::optional<uint64_t> read_number(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word == "max") return std::nullopt;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(word.c_str(), &end, 10);
  if (end == word.c_str()) return std::nullopt;
  return uint64_t(v);
}

// The cgroup limit of this process, the smallest over its cgroup and the ones above it: a job's
// limit may sit on a parent (Slurm's job cgroup above the step's).
std::optional<uint64_t> cgroup_limit(const std::string& root) {
  std::ifstream in(root + "/proc/self/cgroup");
  std::optional<uint64_t> best;
  const auto take = [&](std::optional<uint64_t> v) {
    // v1 says "no limit" with a number near 2^63.
    if (v && *v < (uint64_t(1) << 62)) best = best ? std::min(*best, *v) : *v;
  };
  std::string line;
  while (std::getline(in, line)) {
    // hierarchy-id:controllers:path; v2's line is 0::path.
    const size_t a = line.find(':'), b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1);
    std::string path = line.substr(b + 1);
    std::string base, file;
    if (controllers.empty()) {
      base = root + "/sys/fs/cgroup";
      file = "/memory.max";
    } else if (("," + controllers + ",").find(",memory,") != std::string::npos) {
      base = root + "/sys/fs/cgroup/memory";
      file = "/memory.limit_in_bytes";
    } else {
      continue;
    }
    for (;;) {
      take(read_number(base + path + file));
      if (path.empty() || path == "/") break;
      path = path.substr(0, path.rfind('/'));
    }
  }
  return best;
}

}  // namespace

std::optional<MemoryLimit> machine_memory_limit(const std::string& root) {
  std::optional<MemoryLimit> limit;
  std::ifstream in(root + "/proc/meminfo");
  std::string key;
  uint64_t kib = 0;
  std::string unit;
  while (in >> key >> kib) {
    std::getline(in, unit);
    if (key == "MemAvailable:") {
      limit = MemoryLimit{kib * 1024, "MemAvailable"};
      break;
    }
  }
  if (const auto c = cgroup_limit(root); c && (!limit || *c < limit->bytes))
    limit = MemoryLimit{*c, "the cgroup's memory limit"};
  return limit;
}

void check_memory(int width, int height, std::string_view mode,
                  const selective::MemoryEstimate& estimate, const MemoryLimit& limit) {
  const uint64_t need = estimate.total();
  if (need <= limit.bytes) return;
  throw UsageError("--width/--height: " + std::to_string(width) + "x" + std::to_string(height) +
                   " " + std::string(mode) + " needs about " + selective::format_bytes(need) + " (" +
                   estimate.describe() + "), more than the " + selective::format_bytes(limit.bytes) +
                   " available (" + limit.source +
                   "); choose a smaller size, or --memory-limit SIZE if more is free");
}

}  // namespace sel::app
