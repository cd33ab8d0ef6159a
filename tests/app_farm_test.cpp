// selective farm without a cluster: the pure rules (chunks, batch script, squeue's lines, the
// summary), --dry-run, and every refusal before submission (exit code 2, one line naming the
// problem). Slurm is stood in for by PATH: one without sbatch, or a fake sbatch that refuses.
// The tests on a real one-node cluster are tests/slurm/farm_cluster_test.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/farm_job.h"
#include "app/process.h"

namespace fs = std::filesystem;
using namespace sel::app;

namespace {

const std::string kScene = std::string(SELECTIVE_SOURCE_DIR) + "/scenes/test_room.json";

class FarmDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("selective-farm-" + std::string(info->name()) + "-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "bin");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // A fake sbatch in dir/bin that prints `message` on stderr and exits `code`, and records that
  // it was called.
  void fake_sbatch(const std::string& message, int code) {
    const fs::path p = dir_ / "bin" / "sbatch";
    std::ofstream(p) << "#!/bin/sh\necho called > '" << (dir_ / "sbatch-called").string()
                     << "'\necho '" << message << "' >&2\nexit " << code << "\n";
    fs::permissions(p, fs::perms::owner_all);
  }
  // selective farm ARGS with PATH = dir/bin:/bin:/usr/bin minus any real Slurm (Debian installs
  // its clients in /usr/bin, so /usr/bin is replaced by a folder of links to what sh needs).
  ProcessResult farm(std::vector<std::string> args) {
    const fs::path tools = dir_ / "tools";
    if (!fs::exists(tools)) {
      fs::create_directories(tools);
      for (const char* t : {"sh", "echo", "cat", "env"})
        if (fs::exists(std::string("/usr/bin/") + t))
          fs::create_symlink(std::string("/usr/bin/") + t, tools / t);
    }
    std::vector<std::string> argv = {"/usr/bin/env",
                                     "PATH=" + (dir_ / "bin").string() + ":" + tools.string(),
                                     SELECTIVE_EXE, "farm"};
    argv.insert(argv.end(), args.begin(), args.end());
    return run_process(argv);
  }
  std::string out(const std::string& name = "anim.####.exr") const {
    return (dir_ / "out" / name).string();
  }
  fs::path dir_;
};

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

TEST(FarmChunks, SplitsTheMissingFramesInOrder) {
  const std::vector<FrameRange> r = chunk_frames({0, 1, 2, 3, 4, 5, 6, 7}, 2);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0].first, 0);
  EXPECT_EQ(r[0].last, 1);
  EXPECT_EQ(r[3].first, 6);
  EXPECT_EQ(r[3].last, 7);
  // Gaps: a chunk spans its first to its last missing frame (render --resume skips the rest).
  const std::vector<FrameRange> g = chunk_frames({2, 3, 9, 20, 21}, 3);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].first, 2);
  EXPECT_EQ(g[0].last, 9);
  EXPECT_EQ(g[1].first, 20);
  EXPECT_EQ(g[1].last, 21);
  EXPECT_TRUE(chunk_frames({}, 4).empty());
  EXPECT_EQ(frame_list_text({1, 2, 3, 5, 7, 8}), "1-3, 5, 7-8");
}

TEST(FarmScript, QuotesAndLinesAreAsDocumented) {
  EXPECT_EQ(shell_quote("/a/b-c.exr"), "/a/b-c.exr");
  EXPECT_EQ(shell_quote("a b"), "'a b'");
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_EQ(shell_quote("#"), "'#'");
  EXPECT_EQ(job_name_for("test room/1"), "selective-test_room_1");
  BatchJob job;
  job.job_name = "j";
  job.log_pattern = "/o/j/j-%A_%a.log";
  job.ranges = {{0, 1}, {2, 2}};
  job.array_limit = 3;
  job.sbatch_options = {"--partition=p", "--qos=x"};
  job.render_command = {"/bin/selective", "render",        "/s.json",
                        "--out",          "/o/a.####.exr", "--resume"};
  const std::string s = batch_script(job);
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  for (const char* line :
       {"#SBATCH --job-name=j\n", "#SBATCH --array=0-1%3\n", "#SBATCH --output=/o/j/j-%A_%a.log\n",
        "#SBATCH --partition=p\n", "#SBATCH --qos=x\n", "ranges=(0-1 2)\n",
        "frames=\"${ranges[$SLURM_ARRAY_TASK_ID]}\"\n",
        "exec /bin/selective render /s.json --out '/o/a.####.exr' --resume --frames \"$frames\" "
        "--threads \"${SLURM_CPUS_PER_TASK:-1}\"\n"})
    EXPECT_NE(s.find(line), std::string::npos) << line << "\nin\n" << s;
}

// sbatch splits an #SBATCH line at spaces, takes '#' as a comment and a backslash as an escape
// (its _get_argument): a log folder or an --sbatch-arg with those is double-quoted, escaped.
TEST(FarmScript, SbatchLinesQuoteSpacesHashesAndPercents) {
  EXPECT_EQ(sbatch_quote("--qos=x"), "--qos=x");
  EXPECT_EQ(sbatch_quote("/o/my dir/j-%A_%a.log"), "\"/o/my dir/j-%A_%a.log\"");
  EXPECT_EQ(sbatch_quote("--comment=a \"b\" #1 c\\d 'e'"),
            "\"--comment=a \\\"b\\\" \\#1 c\\\\d 'e'\"");
  EXPECT_EQ(slurm_pattern_folder("/o/100% done"), "/o/100%% done");
  BatchJob job;
  job.job_name = "j";
  job.log_pattern = slurm_pattern_folder("/o/my 100%") + "/j-%A_%a.log";
  job.ranges = {{0, 1}};
  job.sbatch_options = {"--comment=two words"};
  job.render_command = {"/bin/selective", "render", "/s.json"};
  const std::string s = batch_script(job);
  for (const char* line :
       {"#SBATCH --output=\"/o/my 100%%/j-%A_%a.log\"\n", "#SBATCH \"--comment=two words\"\n"})
    EXPECT_NE(s.find(line), std::string::npos) << line << "\nin\n" << s;
}

TEST(FarmQueue, ParsesSqueueTaskLines) {
  EXPECT_EQ(parse_squeue_tasks("12_0\n12_3\n"), (std::set<int>{0, 3}));
  EXPECT_EQ(parse_squeue_tasks("12_[4-6%2]\n12_1\n"), (std::set<int>{1, 4, 5, 6}));
  EXPECT_EQ(parse_squeue_tasks("12_[1,3-4]\n"), (std::set<int>{1, 3, 4}));
  EXPECT_TRUE(parse_squeue_tasks("").empty());
  EXPECT_TRUE(parse_squeue_tasks("12\n").empty());  // not an array task
}

TEST(FarmSummary, AddsTheFramesStats) {
  AnimationSummary s;
  s.frames_total = 3;
  add_frame_stats(&s, R"({"mode": "selective", "width": 10, "height": 10, "samples": 400,
                          "set_frame_s": 0.5, "snapshot_s": 0.25, "saliency_s": 0.25,
                          "allocation_s": 0.5, "trace_s": 1.5, "write_s": 1})");
  add_frame_stats(&s, R"({"mode": "selective", "width": 10, "height": 10, "samples": 800,
                          "trace_s": 2})");
  s.missing = {2};
  EXPECT_EQ(s.frames_complete, 2);
  EXPECT_DOUBLE_EQ(s.frame_time_s, 6.0);
  EXPECT_DOUBLE_EQ(s.mean_frame_s(), 3.0);
  EXPECT_DOUBLE_EQ(s.mean_spp(), 6.0);
  EXPECT_DOUBLE_EQ(s.samples_saved(), 1.0 - 6.0 / 16.0);
  const std::string j = summary_json(s, "room", "job");
  for (const char* key : {"\"frames\": 3", "\"frames_complete\": 2", "\"frames_missing\": \"2\"",
                          "\"mean_frame_s\": 3", "\"mean_spp\": 6", "\"samples_saved\": 0.625",
                          "\"mode\": \"selective\""})
    EXPECT_NE(j.find(key), std::string::npos) << key << " in " << j;
  EXPECT_EQ(summary_line(s),
            "2 of 3 frames, 6.00 s of frame time (3.000 s per frame), mean 6.00 "
            "spp, 62.5 % fewer samples than 16 spp");
  EXPECT_THROW(add_frame_stats(&s, "[1]"), std::exception);
}

// The savings are against each frame's own most samples a pixel may get: a selective frame's
// max_spp, a uniform frame's spp (16 when a stats file has neither).
TEST(FarmSummary, SavingsAreAgainstEachFramesMostSamples) {
  AnimationSummary s;
  s.frames_total = 2;
  add_frame_stats(&s, R"({"mode": "selective", "width": 10, "height": 10, "samples": 200,
                          "max_spp": 8, "spp": 8})");
  add_frame_stats(&s, R"({"mode": "selective", "width": 10, "height": 10, "samples": 200,
                          "max_spp": 8, "spp": 8})");
  EXPECT_DOUBLE_EQ(s.samples_saved(), 1.0 - 2.0 / 8.0);
  EXPECT_NE(summary_line(s).find("75.0 % fewer samples than 8 spp"), std::string::npos)
      << summary_line(s);
  AnimationSummary u;
  add_frame_stats(&u, R"({"mode": "uniform", "width": 10, "height": 10, "samples": 3200,
                          "spp": 32})");
  EXPECT_DOUBLE_EQ(u.samples_saved(), 0.0);
}

TEST_F(FarmDir, DryRunPrintsTheScriptAndSubmitsNothing) {
  fake_sbatch("must not be called", 1);
  const ProcessResult r =
      farm({kScene,     "--frames",        "0-7",         "--chunk",
            "2",        "--out",           out(),         "--width",
            "16",       "--height",        "12",          "--max-spp",
            "2",        "--partition",     "render",      "--time",
            "10:00",    "--cpus-per-task", "2",           "--mem",
            "1G",       "--account",       "vis",         "--array-limit",
            "3",        "--sbatch-arg",    "--qos=short", "--sbatch-arg=--nice=5",
            "--dry-run"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "sbatch-called"));
  const std::string jobdir = (dir_ / "out" / "selective-test_room").string();
  for (const std::string& line :
       {std::string("#SBATCH --job-name=selective-test_room\n"),
        std::string("#SBATCH --array=0-3%3\n"),
        "#SBATCH --output=" + jobdir + "/selective-test_room-%A_%a.log\n",
        std::string("#SBATCH --partition=render\n"), std::string("#SBATCH --time=10:00\n"),
        std::string("#SBATCH --mem=1G\n"), std::string("#SBATCH --account=vis\n"),
        std::string("#SBATCH --cpus-per-task=2\n"), std::string("#SBATCH --qos=short\n"),
        std::string("#SBATCH --nice=5\n"), std::string("ranges=(0-1 2-3 4-5 6-7)\n"),
        std::string(" render ") + kScene + " --out '" + out() +
            "' --max-spp 2 --width 16 "
            "--height 12 --resume --frames \"$frames\" --threads \"${SLURM_CPUS_PER_TASK:-1}\"\n"})
    EXPECT_NE(r.out.find(line), std::string::npos) << line << "\nin\n" << r.out;
  EXPECT_NE(r.err.find("dry run, nothing submitted"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(jobdir)) << "a dry run writes no script";
  // Frames already complete (rendered with the job's settings, which --resume checks) are left
  // out of the script.
  const ProcessResult rendered = run_process({SELECTIVE_EXE, "render", kScene, "--frames", "2-4",
                                              "--width", "16", "--height", "12", "--quiet",
                                              "--out", out()});
  ASSERT_EQ(rendered.exit_code, 0) << rendered.err;
  const ProcessResult again = farm({kScene, "--frames", "0-7", "--chunk", "2", "--out", out(),
                                    "--width", "16", "--height", "12", "--dry-run"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("ranges=(0-1 5-6 7)\n"), std::string::npos) << again.out;
}

// A scene and outputs in folders with spaces (and a quote): the task's command line, as bash
// reads it, gives render each path as one word, and sbatch's --output line is quoted for sbatch.
TEST_F(FarmDir, PathsWithSpacesAreQuotedInTheScript) {
  const fs::path scenes = dir_ / "my scenes";
  fs::create_directories(scenes);
  fs::copy_file(kScene, scenes / "test room.json");
  fs::create_directory_symlink(fs::path(kScene).parent_path() / "meshes", scenes / "meshes");
  const std::string scene = (scenes / "test room.json").string();
  const std::string pattern = (dir_ / "out put's" / "anim ####.exr").string();
  const ProcessResult r = farm({scene, "--frames", "0-3", "--chunk", "2", "--out", pattern,
                                "--width", "16", "--height", "12", "--dry-run"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string jobdir = (dir_ / "out put's" / "selective-test_room").string();
  EXPECT_NE(r.out.find("#SBATCH --output=\"" + jobdir + "/selective-test_room-%A_%a.log\"\n"),
            std::string::npos)
      << r.out;
  const size_t exec = r.out.find("\nexec ");
  ASSERT_NE(exec, std::string::npos) << r.out;
  const std::string command = first_line(r.out.substr(exec + 6));
  // The command's words as bash splits them, with the variables the script sets.
  const ProcessResult words = run_process(
      {"/bin/bash", "-c",
       "frames=0-1; SLURM_CPUS_PER_TASK=3; printf '%s\\n' " + command.substr(command.find(' '))});
  ASSERT_EQ(words.exit_code, 0) << words.err;
  EXPECT_EQ(words.out, "render\n" + scene + "\n--out\n" + pattern +
                           "\n--width\n16\n--height\n12\n--resume\n--frames\n0-1\n--threads\n3\n")
      << command;
}

// Options render has but farm sets itself are refused with what farm does instead.
TEST_F(FarmDir, RefusesTheRenderOptionsFarmSets) {
  fake_sbatch("must not be called", 1);
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--threads", "4"},
       "--threads: farm sets it from each task's --cpus-per-task; leave it out"},
      {{"--threads=4"}, "--threads: farm sets it from each task's --cpus-per-task"},
      {{"--resume"}, "--resume: every task resumes"},
      {{"--force"}, "--force: farm renders only the frames not complete on disk"},
      {{"--quiet"}, "--quiet: each task's progress goes to its log"},
      {{"--frame", "2"}, "--frame: farm takes --frames A-B"},
  };
  for (const auto& [extra, message] : cases) {
    std::vector<std::string> args = {kScene, "--out", out()};
    args.insert(args.end(), extra.begin(), extra.end());
    const ProcessResult r = farm(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(first_line(r.err).rfind("selective farm: " + message, 0), 0u) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "sbatch-called"));
}

// The usage line and the option list name --out's value alike.
TEST_F(FarmDir, HelpNamesOutPatternAlike) {
  const ProcessResult r = farm({"--help"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("--out PATTERN [options]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n  --out PATTERN "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("--out PATH"), std::string::npos) << r.out;
}

TEST_F(FarmDir, WithoutSbatchSaysSlurmIsNeededAndHowToRenderHere) {
  const ProcessResult r = farm({kScene, "--frames", "0-3", "--out", out(), "--spp", "2"});
  EXPECT_EQ(r.exit_code, 2);
  const std::string line = first_line(r.err);
  EXPECT_EQ(line.rfind("selective farm: sbatch not found on PATH", 0), 0u) << r.err;
  EXPECT_NE(line.find("Slurm"), std::string::npos) << line;
  EXPECT_NE(line.find("run: selective render " + kScene + " --frames 0-3 --out '" + out() +
                      "' --spp 2 --resume"),
            std::string::npos)
      << line;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line";
}

TEST_F(FarmDir, RefusesBadChunksFramesScenesAndFoldersBeforeSubmitting) {
  fake_sbatch("must not be called", 1);
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  std::ofstream(dir_ / "file") << "x";
  std::ofstream(dir_ / "bad.json") << "{ \"render\": 3 ";
  const std::vector<Case> cases = {
      {{kScene, "--chunk", "0", "--out", out()}, "--chunk: expected an integer from 1 to 100000"},
      {{kScene, "--chunk", "two", "--out", out()}, "--chunk: expected an integer"},
      {{kScene, "--frames", "5-2", "--out", out()},
       "--frames: expected FIRST-LAST with FIRST <= LAST"},
      {{kScene, "--frames", "0-999", "--out", out()}, "--frames: expected frames from 0 to 47"},
      {{(dir_ / "bad.json").string(), "--out", out()}, "bad.json:"},
      {{(dir_ / "missing.json").string(), "--out", out()}, "missing.json"},
      {{kScene, "--out", (dir_ / "file" / "a.####.exr").string()}, "output folder"},
      {{kScene}, "--out: required"},
      {{kScene, "--out", out(), "--array-limit", "0"}, "--array-limit: expected an integer"},
      {{kScene, "--out", out(), "--sbatch-arg", "qos"}, "--sbatch-arg: expected one sbatch option"},
      {{kScene, "--out", out(), "--job-name", "a/b%c"}, "--job-name: expected letters, digits"},
      {{kScene, "--out", out(), "--spp", "70000"}, "--spp: expected an integer from 1 to 65536"},
      {{kScene, "--out", out("a\nb.####.exr")}, "--out: a path with a line break cannot go"},
      {{kScene, "--out", (dir_ / "back\\slash" / "a.####.exr").string()},
       "--out: the folder of the logs cannot hold a backslash"},
  };
  for (const Case& c : cases) {
    const ProcessResult r = farm(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.message << "\n" << r.err;
    EXPECT_NE(first_line(r.err).find(c.message), std::string::npos)
        << "expected \"" << c.message << "\" in: " << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "sbatch-called"));
}

TEST_F(FarmDir, ShowsWhySbatchRefused) {
  fake_sbatch("sbatch: error: invalid partition specified: nope", 1);
  const ProcessResult r =
      farm({kScene, "--frames", "0-1", "--out", out(), "--spp", "1", "--partition", "nope"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(first_line(r.err),
            "selective farm: sbatch refused the job (exit code 1): sbatch: "
            "error: invalid partition specified: nope");
  EXPECT_TRUE(fs::exists(dir_ / "sbatch-called"));
  // The script it was given stays for the user to read.
  EXPECT_TRUE(fs::exists(dir_ / "out" / "selective-test_room" / "selective-test_room.sbatch"));
}

}  // namespace
