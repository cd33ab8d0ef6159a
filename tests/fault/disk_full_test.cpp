// A disk that fills while a frame is written: the LD_PRELOAD shim fail_writes.c makes the N-th
// write-type call (write, fwrite, fflush, fsync, close, fclose) on a file of the output folder
// fail with ENOSPC and lose its data, for every N from 1 to the number of such calls a frame
// makes (counted by a first run with the shim counting only). After each run:
//   - a run whose write failed exits non-zero, and its first error line names the file whose
//     write failed (the target, not its temporary, not another file of the frame);
//   - no temporary is left in the folder;
//   - a frame with its stats file has every file intact: each image reads back whole, at its size.
// Once into an empty folder, once with --force over a complete frame (where replacing the old
// files frees space, so the writes after the failed one succeed).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/image_io.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p, std::ios::binary).rdbuf();
  return s.str();
}

// The binary under test; SEL_FAULT_SELECTIVE may name another build's (to show that one fails).
std::string selective_exe() {
  const char* other = std::getenv("SEL_FAULT_SELECTIVE");
  return other && *other ? other : SELECTIVE_EXE;
}

struct RunResult {
  int exit_code = -1;
  std::string err;
  std::vector<std::string> log;  // the shim's lines, one per watched call
};

// Runs `selective render` on the small frame into `out`, with the shim armed at call `fail_at`
// (0: count only).
RunResult render(const fs::path& out, const fs::path& work, long fail_at, bool force) {
  const fs::path log = work / "calls.log", err = work / "stderr.txt";
  fs::remove(log);
  std::vector<std::string> args = {selective_exe(), "render",
                                   std::string(SELECTIVE_SOURCE_DIR) + "/scenes/cornell.json",
                                   "--width", "32", "--height", "24", "--mode", "uniform",
                                   "--spp", "2", "--out", out.string() + "/"};
  if (force) args.push_back("--force");
  std::vector<std::string> env = {std::string("LD_PRELOAD=") + FAIL_WRITES_SHIM,
                                  "SEL_FAULT_DIR=" + out.string(), "SEL_FAULT_LOG=" + log.string(),
                                  "SEL_FAULT_AT=" + std::to_string(fail_at)};
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "LD_PRELOAD=", 11) != 0 && std::strncmp(*e, "SEL_FAULT_", 10) != 0)
      env.push_back(*e);
  std::vector<char*> argv, envp;
  for (std::string& a : args) argv.push_back(a.data());
  for (std::string& e : env) envp.push_back(e.data());
  argv.push_back(nullptr);
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  RunResult r;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data()) == 0) {
    int status = 0;
    waitpid(pid, &status, 0);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  posix_spawn_file_actions_destroy(&actions);
  r.err = slurp(err);
  std::istringstream lines(slurp(log));
  for (std::string line; std::getline(lines, line);) r.log.push_back(line);
  return r;
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The file a write of `path` was for: a temporary ".<stem>.tmp-<writer><ext>" is for
// "<stem><ext>" beside it (its writer part has no dot); the folder's own sync is for a file in it.
std::string target_of(const std::string& path, const fs::path& out) {
  if (fs::path(path) == out) return out.string() + "/";
  const fs::path p(path);
  const std::string name = p.filename().string();
  const size_t tmp = name.find(".tmp-");
  if (name.empty() || name[0] != '.' || tmp == std::string::npos) return path;
  const size_t ext = name.find('.', tmp + 5);
  return (p.parent_path() / (name.substr(1, tmp - 1) + (ext == std::string::npos ? "" : name.substr(ext))))
      .string();
}

// Why the frame in `out` is not whole (every file of `reference` there, each image readable at
// the reference's size), or "" when it is.
std::string broken_file(const fs::path& out, const std::vector<std::string>& reference) {
  for (const std::string& name : reference) {
    const fs::path p = out / name;
    if (!fs::exists(p)) return name + " is missing";
    const std::string ext = p.extension().string();
    if (ext != ".exr" && ext != ".png") {
      if (slurp(p).find('}') == std::string::npos) return name + " is cut short";
      continue;
    }
    try {
      const sel::ImageF grey = sel::read_grey(p.string());
      if (grey.width != 32 || grey.height != 24) return name + " has the wrong size";
    } catch (const sel::IoError& e) {
      return e.what();
    }
  }
  return "";
}

// Every call is tried unless SEL_FAULT_STRIDE=k asks for fewer (to run the test against a build
// whose writers make hundreds of small fwrite calls): then every k-th data write, the last one
// to each file, and every other call (flush, sync, close).
bool worth_trying(const std::vector<std::string>& log, long n) {
  const char* stride_text = std::getenv("SEL_FAULT_STRIDE");
  const long stride = stride_text ? std::max(1L, std::atol(stride_text)) : 1;
  const auto kind = [&](long i) {  // "<call> <path>" of the i-th (1-based) call
    const std::string& line = log[size_t(i - 1)];
    return line.substr(line.find(' ') + 1);
  };
  const std::string k = kind(n);
  const bool data = k.rfind("fwrite ", 0) == 0 || k.rfind("write ", 0) == 0;
  return stride == 1 || !data || n % stride == 0 || n == long(log.size()) || kind(n + 1) != k;
}

struct Tally {
  int tried = 0, failed_runs = 0, with_stats = 0;
};

// One run per fault point; every check is an EXPECT so one pass lists every point that is wrong.
Tally fail_every_write(const fs::path& work, const fs::path& ref, bool force) {
  const std::vector<std::string> files = entries(ref);
  const fs::path out = work / (force ? "force" : "fresh");
  const auto prepare = [&] {
    fs::remove_all(out);
    fs::create_directories(out);
    if (force)
      for (const std::string& f : files) fs::copy_file(ref / f, out / f);
  };
  prepare();
  const RunResult counted = render(out, work, 0, force);
  EXPECT_EQ(counted.exit_code, 0) << counted.err;
  const long calls = long(counted.log.size());
  EXPECT_GT(calls, 3) << "the shim saw no writes: is it preloaded?";
  Tally t;
  for (long n = 1; n <= calls; ++n) {
    if (!worth_trying(counted.log, n)) continue;
    prepare();
    const RunResult r = render(out, work, n, force);
    ++t.tried;
    std::string failed;
    for (const std::string& line : r.log)
      if (line.size() > 7 && line.compare(line.size() - 7, 7, " FAILED") == 0) failed = line;
    const std::string where = (force ? "--force, " : "") + std::string("fault at call ") +
                              std::to_string(n) + " (" + failed + "): ";
    EXPECT_FALSE(failed.empty()) << where << "the fault did not happen";
    if (failed.empty()) continue;
    // "<n> <call> <path> FAILED"
    const std::string rest = failed.substr(0, failed.size() - 7);
    const std::string path = rest.substr(rest.find(' ', rest.find(' ') + 1) + 1);
    const std::string first_line = r.err.substr(0, r.err.find('\n'));
    if (r.exit_code != 0) ++t.failed_runs;
    // The render's check that the folder is writable closes an empty probe file, and the
    // frames' lock file (app/frame_lock.h) is never written: a failed close of either loses
    // nothing, so it need not fail the run (the frame is still checked below).
    const std::string file = fs::path(path).filename().string();
    if (file.rfind(".selective-probe-", 0) != 0 && !file.ends_with(".lock")) {
      EXPECT_NE(r.exit_code, 0) << where << "exited 0 after a failed write";
      EXPECT_NE(first_line.find(target_of(path, out)), std::string::npos)
          << where << "the error does not name " << target_of(path, out) << ": " << first_line;
    }
    for (const std::string& name : entries(out))
      EXPECT_EQ(name.find(".tmp-"), std::string::npos) << where << "left " << name;
    const bool has_stats = fs::exists(out / "cornell.stats.json");
    if (has_stats) {
      const std::string broken = broken_file(out, files);
      EXPECT_EQ(broken, "") << where << "stats present but " << broken;
      ++t.with_stats;
    }
  }
  return t;
}

TEST(DiskFull, EveryFailedWriteIsReportedAndNoBrokenFrameLooksComplete) {
  const fs::path work = fs::temp_directory_path() / ("selective-fault-" + std::to_string(getpid()));
  fs::remove_all(work);
  const fs::path ref = work / "reference";
  fs::create_directories(ref);
  const RunResult made = render(ref, work, 0, false);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  ASSERT_TRUE(fs::exists(ref / "cornell.stats.json")) << "the frame's stats are not cornell.stats.json";
  ASSERT_EQ(broken_file(ref, entries(ref)), "");
  const Tally fresh = fail_every_write(work, ref, false);
  const Tally force = fail_every_write(work, ref, true);
  std::cout << "fault points: " << fresh.tried << " into an empty folder (" << fresh.failed_runs
            << " runs exited non-zero, " << fresh.with_stats << " left stats, every file whole), "
            << force.tried << " with --force (" << force.failed_runs << " exited non-zero, "
            << force.with_stats << " left stats, every file whole)\n";
  fs::remove_all(work);
}

}  // namespace
