// A frame marked complete is complete: --force over existing frames interrupted by SIGTERM or
// SIGKILL at random moments, a frame file cut short or replaced, and concurrent runs on the same
// frames. After the run that finishes the job, every frame equals an uninterrupted run's.
// SELECTIVE_STRESS_KILLS sets the number of interruptions (tests/stress/run.sh runs 50).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "core/image_io.h"

namespace fs = std::filesystem;
using namespace sel::test;

namespace {

// Every frame of `got` is the frame of `want`: the same files, the same pixels, and stats.
void expect_same_frames(const fs::path& got, const fs::path& want, int frames) {
  std::vector<std::string> names = entries(want);
  EXPECT_EQ(entries(got), names) << "files differ (temporaries or lock files left?)";
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    if (name.ends_with(".exr")) {
      EXPECT_EQ(sel::read_rgb((got / name).string()).pixels,
                sel::read_rgb((want / name).string()).pixels);
    } else if (name.ends_with(".png")) {
      EXPECT_EQ(slurp(got / name), slurp(want / name));
    }
  }
  int stats = 0;
  for (const std::string& name : names) stats += name.ends_with(".stats.json");
  EXPECT_EQ(stats, frames);
}

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& more) {
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

}  // namespace

// --force over frames made with another seed, stopped by SIGTERM (scancel, preemption) or
// SIGKILL anywhere: a frame with stats is always whole and of the seed its stats record (the
// stats go first and come back last), and --resume --force then finishes the job exactly.
TEST(Frames, ForceInterruptedAnywhereNeverLeavesAMixedFrame) {
  TempDir dir("force-kills");
  const fs::path scene = write_scene(dir, "anim.json", 6);
  const std::vector<std::string> base = {"render", scene.string(), "--width", "48", "--height",
                                         "36",     "--spp",        "2",       "--quiet"};
  const auto pattern = [&](const char* folder) { return (dir / folder / "f.####.exr").string(); };
  ASSERT_EQ(run_selective(with(base, {"--seed", "1", "--out", pattern("seed1")}), dir.path()).exit_code, 0);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_selective(with(base, {"--seed", "0", "--out", pattern("seed0")}), dir.path()).exit_code, 0);
  const double run_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  const fs::path out = dir / "out";

  // Each frame with stats: its images are those of the seed its stats record.
  const auto check_frames = [&](int trial) {
    for (int f = 0; f < 6; ++f) {
      const std::string n = "f.000" + std::to_string(f);
      if (!fs::exists(out / (n + ".stats.json"))) continue;
      SCOPED_TRACE("trial " + std::to_string(trial) + ", " + n);
      const std::string stats = slurp(out / (n + ".stats.json"));
      const bool one = stats.find("; seed=1;") != std::string::npos;
      const fs::path ref = dir / (one ? "seed1" : "seed0");
      EXPECT_EQ(slurp(out / (n + ".png")), slurp(ref / (n + ".png")));
      EXPECT_EQ(slurp(out / (n + ".spp.png")), slurp(ref / (n + ".spp.png")));
      for (const char* ext : {".exr", ".noisy.exr"})
        EXPECT_EQ(sel::read_rgb((out / (n + ext)).string()).pixels,
                  sel::read_rgb((ref / (n + ext)).string()).pixels)
            << ext;
    }
  };
  const char* env = std::getenv("SELECTIVE_STRESS_KILLS");
  const int trials = env ? std::max(1, std::atoi(env)) : 6;
  std::mt19937 rng(20261224);
  std::uniform_real_distribution<double> delay(0.0, run_us);
  int landed = 0;
  bool no_sigkill_leftovers = true;  // no SIGKILL since the folder was last whole
  for (int t = 0; t < trials; ++t) {
    // Every other trial starts again from the old seed's frames, so that the interruptions land
    // in --force's rewrites of old frames.
    if (t % 2 == 0) {
      ASSERT_EQ(run_selective(with(base, {"--seed", "0", "--out", pattern("out"), "--force"}),
                              dir.path())
                    .exit_code,
                0);
      no_sigkill_leftovers = true;
    }
    const Spawned sp =
        spawn_selective(with(base, {"--seed", "1", "--out", pattern("out"), "--force"}), dir.path());
    ASSERT_GT(sp.pid, 0);
    usleep(useconds_t(delay(rng)));
    int status = 0;
    const bool sigkill = t % 3 == 0;
    if (waitpid(sp.pid, &status, WNOHANG) == 0) {
      kill(sp.pid, sigkill ? SIGKILL : SIGTERM);
      ++landed;
      if (sigkill) no_sigkill_leftovers = false;
    }
    finish(sp);
    check_frames(t);
    // A termination signal (not SIGKILL, which cannot be caught) leaves no frame with some files
    // and no stats: the frame it stopped in is removed whole. (A SIGKILL's leftovers stay until
    // a run rewrites or resumes that frame.)
    if (!sigkill && no_sigkill_leftovers)
      for (int f = 0; f < 6; ++f) {
        const std::string n = "f.000" + std::to_string(f);
        const bool complete = fs::exists(out / (n + ".stats.json"));
        for (const char* ext : {".exr", ".png", ".spp.png", ".noisy.exr"})
          EXPECT_EQ(fs::exists(out / (n + ext)), complete)
              << "trial " << t << ": " << n << ext << (complete ? " missing" : " without stats");
      }
    if (HasFatalFailure()) return;
  }
  const RunResult r = run_selective(
      with(base, {"--seed", "1", "--out", pattern("out"), "--force", "--resume"}), dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_frames(out, dir / "seed1", 6);
  std::printf("[ kills    ] %d of %d interruptions landed while --force ran\n", landed, trials);
}

// A file of a complete frame cut short (a disk that filled) or replaced: --resume sees that
// the frame's files are not the ones its stats recorded, says so and renders it again.
TEST(Frames, ResumeRendersAgainAFrameWhoseFilesAreNotItsOwn) {
  TempDir dir("broken");
  const fs::path scene = write_scene(dir, "anim.json", 3);
  const std::vector<std::string> args = {"render", scene.string(), "--width", "32", "--height",
                                         "24",     "--spp",        "2",       "--out",
                                         (dir / "f.####.exr").string(),       "--resume"};
  ASSERT_EQ(run_selective(args, dir.path()).exit_code, 0);
  fs::create_directories(dir / "want");
  for (const std::string& n : entries(dir.path()))
    if (n.rfind("f.", 0) == 0) fs::copy_file(dir / n, dir / "want" / n);
  const std::string exr = slurp(dir / "f.0001.exr");
  std::ofstream(dir / "f.0001.exr", std::ios::binary) << exr.substr(0, exr.size() / 2);
  fs::copy_file(dir / "want" / "f.0000.png", dir / "f.0002.png", fs::copy_options::overwrite_existing);
  const RunResult r = run_selective(args, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: frame 1 is not complete (f.0001.exr is "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("warning: frame 2 is not complete (f.0002.png is "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("1 complete frame skipped"), std::string::npos) << r.err;
  EXPECT_EQ(sel::read_rgb((dir / "f.0001.exr").string()).pixels,
            sel::read_rgb((dir / "want" / "f.0001.exr").string()).pixels);
  EXPECT_EQ(slurp(dir / "f.0002.png"), slurp(dir / "want" / "f.0002.png"));
  // Replaced by a file of the same size, the hash still tells.
  const std::string png = slurp(dir / "f.0002.png");
  std::string flipped = png;
  flipped[flipped.size() / 2] ^= 1;
  std::ofstream(dir / "f.0002.png", std::ios::binary) << flipped;
  const RunResult again = run_selective(args, dir.path());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("(f.0002.png is not the file the frame wrote"), std::string::npos)
      << again.err;
  EXPECT_EQ(slurp(dir / "f.0002.png"), png);
}

// Two and four runs with --resume on the same frames at once: each frame is rendered by one of
// them (the others leave it, locked, to it), every run exits 0, and the frames are whole.
TEST(Frames, ConcurrentResumeRunsShareTheFrames) {
  TempDir dir("concurrent");
  const fs::path scene = write_scene(dir, "anim.json", 8);
  const std::vector<std::string> base = {"render", scene.string(), "--width", "48",
                                         "--height", "36",         "--spp",   "2"};
  ASSERT_EQ(run_selective(with(base, {"--quiet", "--out", (dir / "want" / "f.####.exr").string()}),
                          dir.path())
                .exit_code,
            0);
  for (const int runs : {2, 4}) {
    SCOPED_TRACE(std::to_string(runs) + " runs");
    const fs::path out = dir / ("out" + std::to_string(runs));
    std::vector<Spawned> started;
    for (int i = 0; i < runs; ++i)
      started.push_back(spawn_selective(
          with(base, {"--resume", "--out", (out / "f.####.exr").string()}), dir.path()));
    int left_to_others = 0;
    for (const Spawned& s : started) {
      const RunResult r = finish(s);
      EXPECT_EQ(r.exit_code, 0) << r.err;
      left_to_others += r.err.find("left to another run") != std::string::npos;
    }
    expect_same_frames(out, dir / "want", 8);
    std::printf("[ runs     ] %d at once: %d of them left frames to another\n", runs,
                left_to_others);
  }
}

// Without --resume a second run on a frame another holds waits for it, then writes the frame
// whole: two --force runs with different seeds leave every frame of one seed, never a mix.
TEST(Frames, ConcurrentForceRunsNeverMixAFrame) {
  TempDir dir("force-race");
  const fs::path scene = write_scene(dir, "anim.json", 6);
  const std::vector<std::string> base = {"render", scene.string(), "--width", "48", "--height",
                                         "36",     "--spp",        "2",       "--quiet"};
  for (const char* seed : {"0", "1"})
    ASSERT_EQ(run_selective(with(base, {"--seed", seed, "--out",
                                        (dir / ("seed" + std::string(seed)) / "f.####.exr").string()}),
                            dir.path())
                  .exit_code,
              0);
  const std::string out = (dir / "out" / "f.####.exr").string();
  const Spawned a = spawn_selective(with(base, {"--seed", "0", "--force", "--out", out}), dir.path());
  const Spawned b = spawn_selective(with(base, {"--seed", "1", "--force", "--out", out}), dir.path());
  EXPECT_EQ(finish(a).exit_code, 0);
  EXPECT_EQ(finish(b).exit_code, 0);
  for (int f = 0; f < 6; ++f) {
    const std::string n = "f.000" + std::to_string(f);
    const std::string png = slurp(dir / "out" / (n + ".png"));
    const bool zero = png == slurp(dir / "seed0" / (n + ".png"));
    const fs::path from = dir / (zero ? "seed0" : "seed1");
    EXPECT_TRUE(zero || png == slurp(from / (n + ".png"))) << n << ".png of neither run";
    EXPECT_EQ(slurp(dir / "out" / (n + ".spp.png")), slurp(from / (n + ".spp.png"))) << n;
    for (const char* ext : {".exr", ".noisy.exr"})
      EXPECT_EQ(sel::read_rgb((dir / "out" / (n + ext)).string()).pixels,
                sel::read_rgb((from / (n + ext)).string()).pixels)
          << n << ext << " of another seed than its .png";
  }
}
