// Running the selective binary from a test: a temporary folder per test, a process with its
// stdout and stderr captured, a tiny scene, and the readers the checks share. For app_*_test.cpp
// (their CMake target defines SELECTIVE_EXE).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace sel::test {

namespace fs = std::filesystem;

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
  std::string first_err_line() const { return err.substr(0, err.find('\n')); }
  size_t err_lines() const { return size_t(std::count(err.begin(), err.end(), '\n')); }
};

inline std::string slurp(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p, std::ios::binary).rdbuf();
  return s.str();
}

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "selective-cli-" + tag + "-" + info->name() + "-" + std::to_string(getpid());
    std::replace(name.begin(), name.end(), '/', '_');
    path_ = fs::temp_directory_path() / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
};

// A started selective process whose stdout and stderr go to files.
struct Spawned {
  pid_t pid = -1;
  std::string out_path, err_path;
};

inline Spawned spawn_selective(const std::vector<std::string>& args, const fs::path& cwd) {
  static int counter = 0;  // one per test binary: each has its own pid
  const std::string capture =
      (fs::temp_directory_path() /
       ("selective-capture-" + std::to_string(getpid()) + "-" + std::to_string(counter++)))
          .string();
  Spawned s{-1, capture + ".out", capture + ".err"};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, s.out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, s.err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  std::vector<std::string> all = {SELECTIVE_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> cargs;
  for (std::string& a : all) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  const int rc = posix_spawn(&s.pid, SELECTIVE_EXE, &actions, nullptr, cargs.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  EXPECT_EQ(rc, 0) << "cannot start " << SELECTIVE_EXE;
  if (rc != 0) s.pid = -1;
  return s;
}

inline RunResult finish(const Spawned& s) {
  RunResult r;
  if (s.pid > 0) {
    int status = 0;
    waitpid(s.pid, &status, 0);
    // A crash must fail the test visibly, not look like some exit code.
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  r.out = slurp(s.out_path);
  r.err = slurp(s.err_path);
  fs::remove(s.out_path);
  fs::remove(s.err_path);
  return r;
}

inline RunResult run_selective(const std::vector<std::string>& args, const fs::path& cwd) {
  return finish(spawn_selective(args, cwd));
}

// A floor lit by a small downward-facing lamp, seen from above and in front.
inline std::string tiny_scene(int frames) {
  std::string s = R"({
  "render": { "width": 16, "height": 16, "spp": 2, "max_depth": 2 },
  "camera": { "eye": [0, 1.5, 3], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 50 },
  "materials": {
    "grey": { "type": "plastic", "colour": [0.5, 0.5, 0.5] },
    "lamp": { "type": "light", "emission": [10, 10, 10] }
  },
  "objects": [
    { "name": "floor", "material": "grey", "shape": "quad",
      "vertices": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] },
    { "name": "lamp", "material": "lamp", "shape": "quad",
      "vertices": [[-0.2, 1, -0.2], [0.2, 1, -0.2], [0.2, 1, 0.2], [-0.2, 1, 0.2]])";
  if (frames > 1)
    s += R"(,
      "animation": [ { "frame": 0, "translate": [0, 0, 0] },
                     { "frame": )" +
         std::to_string(frames - 1) + R"(, "translate": [0.3, 0, 0] } ])";
  s += " }\n  ]";
  if (frames > 1)
    s += ",\n  \"animation\": { \"frames\": " + std::to_string(frames) + ", \"fps\": 24 }";
  s += "\n}\n";
  return s;
}

inline fs::path write_scene(const TempDir& dir, const std::string& name, int frames) {
  const fs::path p = dir / name;
  std::ofstream(p) << tiny_scene(frames);
  return p;
}

inline std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The number after "key": in a flat JSON object, or NaN.
inline double json_value(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)[,\n]");
  std::smatch m;
  return std::regex_search(json, m, re) ? std::stod(m[1]) : NAN;
}

}  // namespace sel::test
