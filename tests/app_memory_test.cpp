// render's memory check (app/memory_limit.h): a frame whose estimate exceeds --memory-limit (or
// the machine's available memory) is refused with the numbers, exit 2, before any output; a
// small frame passes; the limit is read from /proc/meminfo and the cgroup.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/memory_limit.h"
#include "cli_harness.h"

namespace fs = std::filesystem;
using namespace sel::test;

namespace {

TEST(Memory, AFrameOverTheLimitIsRefusedBeforeAnyOutput) {
  TempDir dir("memory");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const fs::path out = dir / "out";
  const RunResult r = run_selective({"render", scene.string(), "--width", "8192", "--height",
                                     "8192", "--memory-limit", "4G", "--out", out.string() + "/"},
                                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("--width/--height: 8192x8192 selective needs about "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("snapshot "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("more than the 4.0 GiB available (--memory-limit)"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(out)) << "nothing written, not even the folder";
  EXPECT_TRUE(r.out.empty());

  // Uniform needs less, but 8192x8192 is still more than 1 GiB.
  const RunResult u = run_selective({"render", scene.string(), "--mode", "uniform", "--width",
                                     "8192", "--height", "8192", "--memory-limit", "1G", "--out",
                                     out.string() + "/"},
                                    dir.path());
  EXPECT_EQ(u.exit_code, 2) << u.err;
  EXPECT_NE(u.err.find("8192x8192 uniform needs about "), std::string::npos) << u.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Memory, ASmallFrameIsAccepted) {
  TempDir dir("memory");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const RunResult r = run_selective({"render", scene.string(), "--width", "32", "--height", "24",
                                     "--memory-limit", "1G", "--quiet", "--out",
                                     (dir / "o").string() + "/"},
                                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "o" / "tiny.stats.json"));
  // And without --memory-limit, against the machine's.
  const RunResult m = run_selective({"render", scene.string(), "--mode", "uniform", "--quiet",
                                     "--out", (dir / "m").string() + "/"},
                                    dir.path());
  EXPECT_EQ(m.exit_code, 0) << m.err;
}

TEST(Memory, ABadLimitIsRefused) {
  TempDir dir("memory");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  for (const char* bad : {"", "4X", "G", "-1G", "1.2.3M", "0"}) {
    const RunResult r =
        run_selective({"render", scene.string(), "--memory-limit", bad, "--out",
                       (dir / "o").string() + "/"},
                      dir.path());
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_EQ(r.first_err_line().rfind("selective render: --memory-limit: ", 0), 0u)
        << bad << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "o"));
  }
}

TEST(Memory, SizesAreBinary) {
  using sel::app::parse_memory_size;
  EXPECT_EQ(parse_memory_size("--m", "4G"), uint64_t(4) << 30);
  EXPECT_EQ(parse_memory_size("--m", "512M"), uint64_t(512) << 20);
  EXPECT_EQ(parse_memory_size("--m", "1.5g"), uint64_t(3) << 29);
  EXPECT_EQ(parse_memory_size("--m", "2GiB"), uint64_t(2) << 30);
  EXPECT_EQ(parse_memory_size("--m", "2GB"), uint64_t(2) << 30);
  EXPECT_EQ(parse_memory_size("--m", "1T"), uint64_t(1) << 40);
  EXPECT_EQ(parse_memory_size("--m", "1000"), 1000u);
  EXPECT_THROW(parse_memory_size("--m", "4 G"), sel::app::UsageError);
  EXPECT_THROW(parse_memory_size("--m", "4Gx"), sel::app::UsageError);
}

// A fake root with /proc and /sys/fs/cgroup files.
void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

TEST(Memory, TheMachinesLimitIsTheSmallerOfMemAvailableAndTheCgroup) {
  TempDir dir("memory");
  const fs::path root = dir.path();
  write(root / "proc/meminfo",
        "MemTotal:       16000000 kB\nMemFree:         1000000 kB\n"
        "MemAvailable:    8000000 kB\n");
  write(root / "proc/self/cgroup", "0::/job/step\n");
  auto l = sel::app::machine_memory_limit(root.string());
  ASSERT_TRUE(l);
  EXPECT_EQ(l->bytes, 8000000ull * 1024);
  EXPECT_EQ(l->source, "MemAvailable");
  write(root / "sys/fs/cgroup/job/step/memory.max", "max\n");
  write(root / "sys/fs/cgroup/job/memory.max", "2147483648\n");  // on the parent, as Slurm's
  l = sel::app::machine_memory_limit(root.string());
  ASSERT_TRUE(l);
  EXPECT_EQ(l->bytes, uint64_t(2) << 30);
  EXPECT_EQ(l->source, "the cgroup's memory limit");
  // cgroup v1: the memory controller's limit_in_bytes; "no limit" is a number near 2^63.
  write(root / "proc/self/cgroup", "4:cpu,cpuacct:/a\n3:memory:/b\n");
  write(root / "sys/fs/cgroup/memory/b/memory.limit_in_bytes", "9223372036854771712\n");
  l = sel::app::machine_memory_limit(root.string());
  ASSERT_TRUE(l);
  EXPECT_EQ(l->source, "MemAvailable");
  write(root / "sys/fs/cgroup/memory/b/memory.limit_in_bytes", "1073741824\n");
  l = sel::app::machine_memory_limit(root.string());
  ASSERT_TRUE(l);
  EXPECT_EQ(l->bytes, uint64_t(1) << 30);
}

}  // namespace
