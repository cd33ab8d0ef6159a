// selective analyze as a process: what it says about too few answers, where it says it wrote its
// files, and the file and line of an answer that does not fit the manifest (exit code 2, one
// line). The statistics and the chart are tests/eval_two_afc_test.cpp's.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/process.h"

namespace fs = std::filesystem;
using sel::app::ProcessResult;
using sel::app::run_process;

namespace {

class Analyze : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("selective-analyze-" + std::string(info->name()) + "-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "manifest.json")
        << R"({ "pairs": [ { "id": "a-0", "scene": "a", "kind": "still", "reference": 1 },
                           { "id": "b-0", "scene": "b", "kind": "still", "reference": 2 } ] })";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  ProcessResult analyze(std::vector<std::string> answers) const {
    std::vector<std::string> argv = {SELECTIVE_EXE, "analyze"};
    argv.insert(argv.end(), answers.begin(), answers.end());
    for (const std::string& a : {std::string("--manifest"), (dir_ / "manifest.json").string(),
                                 std::string("--out"), (dir_ / "out").string()})
      argv.push_back(a);
    return run_process(argv);
  }
  fs::path dir_;
};

size_t lines(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

// One answer cannot be tested at 0.05 (6 are needed): said so, not "indistinguishable". The
// files written are named on stderr.
TEST_F(Analyze, OneAnswerIsTooFewAndTheFilesAreNamed) {
  const ProcessResult r = analyze({file("one.csv", "participant,pair,picked\nann,a-0,1\n")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| a-0 | a | 1 | 1 | 1.00 | 1 | too few answers to test at alpha = 0.05 "
                       "(6 needed) |"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("indistinguishable"), std::string::npos) << r.out;
  const std::string out = (dir_ / "out").string();
  EXPECT_EQ(r.err, "selective analyze: 1 answers from 1 participants -> " + out +
                       "/analysis.md, analysis.csv, analysis.svg\n");
  for (const char* f : {"analysis.md", "analysis.csv", "analysis.svg"})
    EXPECT_TRUE(fs::is_regular_file(dir_ / "out" / f)) << f;
}

TEST_F(Analyze, AnUnknownPairOrASecondAnswerNamesItsFileAndLine) {
  const std::string one = file("one.csv", "participant,pair,picked\nann,a-0,1\nann,c-9,2\n");
  ProcessResult r = analyze({one});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "selective analyze: " + one +
                       ":3: answer of ann names pair \"c-9\", which the manifest does not have\n");
  const std::string first = file("first.csv", "participant,pair,picked\nann,a-0,1\n");
  const std::string again = file("again.csv", "participant,pair,picked\nbob,b-0,2\nann,a-0,2\n");
  r = analyze({first, again});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "selective analyze: " + again + ":3: ann answered pair a-0 twice (first at " +
                       first + ":2)\n");
  EXPECT_EQ(lines(r.err), 1u);
  EXPECT_FALSE(fs::exists(dir_ / "out")) << "nothing written on an error";
}

}  // namespace
