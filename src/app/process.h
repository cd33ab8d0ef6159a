// Running another program (the Slurm clients: sbatch, squeue, sacct) and reading what it says.
// posix_spawn with pipes, no shell: arguments are passed as they are, never re-parsed.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sel::app {

struct ProcessResult {
  bool started = false;  // false: the program could not be run (then exit_code is 127)
  int exit_code = 127;   // 128 + N when it was killed by signal N
  std::string out;       // all of its stdout
  std::string err;       // all of its stderr
};

// Runs argv[0] (looked up on PATH when it has no '/') with argv, waits for it to end.
ProcessResult run_process(const std::vector<std::string>& argv);

// The first executable `name` on PATH, or nothing.
std::optional<std::string> find_on_path(std::string_view name);

}  // namespace sel::app
