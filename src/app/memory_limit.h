// The memory a render may use, and the refusal of one that will not fit (render's --memory-limit,
// else what the machine has free): so that a frame too large fails in a second with the
// numbers rather than after minutes, in whichever allocation comes first.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "selective/memory_estimate.h"

namespace sel::app {

// "4G", "512M", "1.5G", "800000K", "4GiB", "4GB", a plain number of bytes: K, M, G, T are powers of
// 1024, as Slurm's --mem and docker's --memory read them. UsageError naming `option` otherwise.
uint64_t parse_memory_size(std::string_view option, std::string_view text);

struct MemoryLimit {
  uint64_t bytes = 0;
  std::string source;  // what it is, for the message: "--memory-limit", "MemAvailable", ...
};

// The smallest of MemAvailable (/proc/meminfo) and the cgroup's limit (v2 memory.max, or v1
// memory.limit_in_bytes, of this process's cgroup and its parents); nullopt if none is readable.
// `root` replaces "/" for tests.
std::optional<MemoryLimit> machine_memory_limit(const std::string& root = "");

// UsageError naming --width/--height when the estimate exceeds the limit, e.g. "--width/--height:
// 8192x8192 selective needs about 27.1 GiB (image and features 14.5 GiB, snapshot 8.3 GiB, ...),
// more than the 4.0 GiB available (--memory-limit)".
void check_memory(int width, int height, std::string_view mode,
                  const selective::MemoryEstimate& estimate, const MemoryLimit& limit);

}  // namespace sel::app
