// selective farm on a real one-node Slurm cluster on loopback (tests/slurm/cluster.sh, started
// and stopped around these tests by ctest fixtures; see tests/CMakeLists.txt). Where Slurm
// cannot run (not root, packages missing) the cluster script writes the reason and every test
// here reports SKIPPED with it; where it should run but a daemon fails, the tests fail.
//
// - An 8-frame selective animation in chunks of 2, waited on, equals a single-process render
//   pixel for pixel in every file (EXR floats, PNG, sample map): the shards' habituation replay
//   gives the frames a full run gives.
// - One array task cancelled while it renders leaves no temporary and no frame without its
//   stats; --wait then names the missing frames and the log; the same command again renders
//   only those, and the result equals the uninterrupted render.
// - A scene and outputs in folders with spaces, '#' and '%': sbatch reads the quoted #SBATCH
//   --output (its log per task, with the job id and task filled in), bash the quoted command.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/process.h"
#include "core/image_io.h"

namespace fs = std::filesystem;
using sel::app::ProcessResult;
using sel::app::run_process;

namespace {

const std::string kScene = std::string(SELECTIVE_SOURCE_DIR) + "/scenes/test_room.json";
const fs::path kClusterDir = SELECTIVE_SLURM_DIR;

std::string slurp(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p, std::ios::binary).rdbuf();
  return s.str();
}

class FarmCluster : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string status = slurp(kClusterDir / "status");
    // Slurm should run here but did not (ctest does not get this far: the start fixture failed).
    if (status.rfind("fail", 0) == 0) FAIL() << "the Slurm cluster did not start: " << status;
    if (status.rfind("ok", 0) != 0)
      GTEST_SKIP() << "no Slurm cluster: "
                   << (status.empty() ? "tests/slurm/cluster.sh start did not run (status file "
                                        "missing in " +
                                            kClusterDir.string() + ")"
                                      : status);
    ::setenv("SLURM_CONF", (kClusterDir / "slurm.conf").c_str(), 1);
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = kClusterDir / "work" / info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ProcessResult selective(std::vector<std::string> args) {
    args.insert(args.begin(), SELECTIVE_EXE);
    return run_process(args);
  }
  // Frames 0-7 rendered by one process into dir_/ref, the farm's reference.
  void render_reference(const std::vector<std::string>& opts) {
    std::vector<std::string> ref = {"render", kScene, "--frames", "0-7", "--quiet", "--out",
                                    (dir_ / "ref" / "anim.####.exr").string()};
    ref.insert(ref.end(), opts.begin(), opts.end());
    const ProcessResult r = selective(ref);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  fs::path dir_;
};

std::string frame_file(const fs::path& folder, int f, const char* ext) {
  return (folder / ("anim.000" + std::to_string(f) + ext)).string();
}

// Every channel of every pixel of the three images of frames 0-7, exactly.
void expect_same_frames(const fs::path& a, const fs::path& b) {
  for (int f = 0; f < 8; ++f)
    for (const char* ext : {".exr", ".png", ".spp.png"}) {
      const sel::ImageRGB x = sel::read_rgb(frame_file(a, f, ext));
      const sel::ImageRGB y = sel::read_rgb(frame_file(b, f, ext));
      ASSERT_EQ(x.width, y.width);
      ASSERT_EQ(x.height, y.height);
      size_t differ = 0;
      for (size_t i = 0; i < x.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) differ += x.pixels[i][c] != y.pixels[i][c];
      EXPECT_EQ(differ, 0u) << "frame " << f << ext << ": channels that differ";
    }
}

// No writer's temporary (".<stem>.tmp-<pid>-<n><ext>") and no frame with some files but not its
// stats file, which is written last.
void expect_no_partial_files(const fs::path& folder) {
  for (const auto& e : fs::directory_iterator(folder)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << "temporary left: " << name;
  }
  // Both ways: a frame with stats has every file, and one without (a task cancelled in its
  // writes) has none: the cancelled render removed what it had written of it.
  for (int f = 0; f < 8; ++f) {
    const bool complete = fs::exists(frame_file(folder, f, ".stats.json"));
    for (const char* ext : {".exr", ".png", ".spp.png"})
      EXPECT_EQ(fs::exists(frame_file(folder, f, ext)), complete)
          << "frame " << f << ext << (complete ? " missing beside its stats" : " without stats");
  }
}

TEST_F(FarmCluster, ChunksOfTwoEqualASingleProcessRender) {
  const std::vector<std::string> opts = {"--width", "64", "--height", "48", "--max-spp", "8"};
  render_reference(opts);
  if (HasFatalFailure()) return;

  std::vector<std::string> farm = {
      "farm",       kScene,   "--frames", "0-7",
      "--chunk",    "2",      "--out",    (dir_ / "farm" / "anim.####.exr").string(),
      "--wait",     "--poll", "0.5",      "--job-name",
      "farm-chunks"};
  farm.insert(farm.end(), opts.begin(), opts.end());
  const auto t0 = std::chrono::steady_clock::now();
  const ProcessResult f = selective(farm);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(f.exit_code, 0) << f.out << f.err;
  std::printf("farm --wait of 8 frames in 4 tasks: %.1f s\n", seconds);
  EXPECT_NE(f.out.find("farm: submitted job "), std::string::npos) << f.out;
  EXPECT_NE(f.out.find("4 tasks for 8 frames"), std::string::npos) << f.out;
  EXPECT_NE(f.err.find("8/8 frames"), std::string::npos) << "progress line: " << f.err;
  EXPECT_NE(f.out.find("animation: 8 of 8 frames"), std::string::npos) << f.out;
  expect_same_frames(dir_ / "ref", dir_ / "farm");

  // Beside the outputs: the script, a log per task, the summary.
  const fs::path job = dir_ / "farm" / "farm-chunks";
  EXPECT_TRUE(fs::exists(job / "farm-chunks.sbatch"));
  int logs = 0;
  for (const auto& e : fs::directory_iterator(job)) logs += e.path().extension() == ".log";
  EXPECT_EQ(logs, 4);
  const std::string summary = slurp(job / "summary.json");
  EXPECT_NE(summary.find("\"frames_complete\": 8"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"mode\": \"selective\""), std::string::npos) << summary;

  // Nothing is missing: the same command submits nothing.
  const ProcessResult again = selective(farm);
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("are complete; nothing to submit"), std::string::npos) << again.out;

  // Without --wait: the job id is printed and the command returns. While that job is queued or
  // running, the same command is refused (it would render the same frames twice).
  for (int f : {6, 7})
    for (const char* ext : {".exr", ".png", ".spp.png", ".stats.json"})
      fs::remove(frame_file(dir_ / "farm", f, ext));
  std::vector<std::string> no_wait = farm;
  const auto wait_option = std::find(no_wait.begin(), no_wait.end(), "--wait");
  no_wait.erase(wait_option, wait_option + 3);  // --wait --poll 0.5
  const ProcessResult submitted = selective(no_wait);
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  std::smatch id;
  const std::string out_text = submitted.out;
  ASSERT_TRUE(std::regex_search(out_text, id,
                                std::regex("submitted job ([0-9]+): 1 tasks for 2 "
                                           "frames \\(6-7 of 0-7")))
      << submitted.out;
  const ProcessResult twice = selective(no_wait);
  EXPECT_EQ(twice.exit_code, 2) << twice.err;
  EXPECT_NE(twice.err.find("selective farm: job " + id[1].str() +
                           " (\"farm-chunks\") is still queued or running"),
            std::string::npos)
      << twice.err;
  for (int i = 0; i < 600; ++i) {  // until the job has left the queue (at most 60 s)
    const ProcessResult q = run_process({"squeue", "-h", "-j", id[1].str(), "-o", "%i"});
    if (q.exit_code == 0 && q.out.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  expect_same_frames(dir_ / "ref", dir_ / "farm");
}

TEST_F(FarmCluster, PathsWithSpacesHashesAndPercentsReachTheTasks) {
  const fs::path scenes = dir_ / "my scenes #2";
  fs::create_directories(scenes);
  fs::copy_file(kScene, scenes / "test room.json");
  fs::create_directory_symlink(fs::path(kScene).parent_path() / "meshes", scenes / "meshes");
  const fs::path out = dir_ / "out put #1 100%";
  const ProcessResult f = selective(
      {"farm", (scenes / "test room.json").string(), "--frames", "0-1", "--chunk", "1", "--out",
       (out / "anim ####.exr").string(), "--wait", "--poll", "0.5", "--job-name", "farm-paths",
       "--width", "16", "--height", "12", "--max-spp", "2"});
  ASSERT_EQ(f.exit_code, 0) << f.out << f.err;
  for (int frame : {0, 1})
    for (const char* ext : {".exr", ".png", ".spp.png", ".stats.json"})
      EXPECT_TRUE(fs::exists(out / ("anim 000" + std::to_string(frame) + ext))) << frame << ext;
  std::vector<std::string> logs;
  for (const auto& e : fs::directory_iterator(out / "farm-paths"))
    if (e.path().extension() == ".log") logs.push_back(e.path().filename().string());
  std::sort(logs.begin(), logs.end());
  ASSERT_EQ(logs.size(), 2u) << "logs in " << (out / "farm-paths");
  for (size_t t = 0; t < 2; ++t)
    EXPECT_TRUE(std::regex_match(logs[t], std::regex("farm-paths-[0-9]+_" + std::to_string(t) +
                                                     "\\.log")))
        << logs[t];
}

TEST_F(FarmCluster, CancelledTaskIsFinishedByRunningTheSameCommandAgain) {
  // Frames of ~0.5 s each on one CPU, so that the cancel lands while task 1 renders.
  const std::vector<std::string> opts = {"--width",   "96", "--height",   "72",
                                         "--max-spp", "64", "--mean-spp", "40"};
  render_reference(opts);
  if (HasFatalFailure()) return;

  const fs::path out = dir_ / "farm";
  std::vector<std::string> farm = {
      "farm",       kScene,   "--frames", "0-7",
      "--chunk",    "4",      "--out",    (out / "anim.####.exr").string(),
      "--wait",     "--poll", "0.5",      "--job-name",
      "farm-cancel"};
  farm.insert(farm.end(), opts.begin(), opts.end());
  ProcessResult first;
  std::thread waiting([&] { first = selective(farm); });

  // Task 1 renders frames 4-7: cancel it once its first frame is on disk.
  const auto t0 = std::chrono::steady_clock::now();
  std::string job_id;
  bool cancelled = false;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    if (job_id.empty()) {
      const ProcessResult q = run_process({"squeue", "-h", "--name=farm-cancel", "-o", "%A"});
      job_id = q.out.substr(0, q.out.find('\n'));
    }
    if (!job_id.empty() && fs::exists(frame_file(out, 4, ".stats.json"))) {
      const ProcessResult c = run_process({"scancel", job_id + "_1"});
      EXPECT_EQ(c.exit_code, 0) << c.err;
      cancelled = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  waiting.join();
  ASSERT_TRUE(cancelled) << "frame 4 never appeared: " << first.out << first.err;
  expect_no_partial_files(out);
  std::vector<int> missing;
  for (int f = 0; f < 8; ++f)
    if (!fs::exists(frame_file(out, f, ".stats.json"))) missing.push_back(f);
  ASSERT_FALSE(missing.empty()) << "task 1 ended before the cancel reached it";
  EXPECT_EQ(missing.back(), 7);
  EXPECT_LT(missing.front(), 8);
  EXPECT_GT(missing.front(), 4);
  EXPECT_EQ(first.exit_code, 1) << first.out << first.err;
  EXPECT_NE(first.err.find("farm: task 1 (frames 4-7) ended without frames"), std::string::npos)
      << first.err;
  EXPECT_NE(first.err.find("farm-cancel-" + job_id + "_1.log"), std::string::npos) << first.err;
  EXPECT_NE(first.err.find("frames are missing"), std::string::npos) << first.err;

  // The frames that were complete are not rendered again.
  std::vector<std::string> kept;
  for (int f = 0; f < missing.front(); ++f)
    kept.push_back(slurp(frame_file(out, f, ".stats.json")));
  const ProcessResult second = selective(farm);
  ASSERT_EQ(second.exit_code, 0) << second.out << second.err;
  const std::string only = std::to_string(missing.size()) + " frames (" +
                           (missing.size() == 1 ? std::to_string(missing[0])
                                                : std::to_string(missing.front()) + "-" +
                                                      std::to_string(missing.back())) +
                           " of 0-7";
  EXPECT_NE(second.out.find("1 tasks for " + only), std::string::npos)
      << "expected \"" << only << "\" in " << second.out;
  for (int f = 0; f < missing.front(); ++f)
    EXPECT_EQ(slurp(frame_file(out, f, ".stats.json")), kept[size_t(f)]) << "frame " << f;
  expect_no_partial_files(out);
  expect_same_frames(dir_ / "ref", out);
}

}  // namespace
