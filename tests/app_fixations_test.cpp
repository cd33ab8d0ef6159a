// `selective saliency --image ... --fixations FILE.csv` as a user meets it: several pictures and
// folders in one run, the report's files and table, pictures without fixations, --maps and
// --stems, existing outputs, and malformed input named by file and line with exit code 2.
// Tiny synthetic pictures and a CSV written here, so it always runs.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "core/image_io.h"

extern char** environ;

namespace fs = std::filesystem;

namespace {

struct RunResult {
  int exit_code = -1;
  std::string out, err;
  size_t err_lines() const { return size_t(std::count(err.begin(), err.end(), '\n')); }
};

std::string slurp(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p, std::ios::binary).rdbuf();
  return s.str();
}

RunResult run_selective(const std::vector<std::string>& args, const fs::path& dir) {
  const std::string out_path = (dir / "stdout.txt").string(),
                    err_path = (dir / "stderr.txt").string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  std::vector<std::string> all = {SELECTIVE_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> cargs;
  for (std::string& a : all) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  pid_t pid = -1;
  RunResult r;
  if (posix_spawn(&pid, SELECTIVE_EXE, &actions, nullptr, cargs.data(), environ) == 0) {
    int status = 0;
    waitpid(pid, &status, 0);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  posix_spawn_file_actions_destroy(&actions);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  return r;
}

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("selective-fixations-" + std::string(info->name()) + "-" + std::to_string(getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& s) const { return path_ / s; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// A grey 96x72 picture with a bright red square at (x0, y0), 16 px across.
void write_picture(const fs::path& p, int x0, int y0) {
  sel::ImageRGB img(96, 72, sel::vec3(0.2f));
  for (int y = y0; y < y0 + 16; ++y)
    for (int x = x0; x < x0 + 16; ++x) img.at(x, y) = sel::vec3(0.9f, 0.1f, 0.1f);
  sel::write_png(p.string(), img);
}

// Five observers with four fixations each on the square, and one fixation elsewhere.
std::string fixation_rows(const std::string& stem, int x0, int y0) {
  std::string s;
  for (int subject = 0; subject < 5; ++subject) {
    for (int i = 0; i < 4; ++i)
      s += stem + "," + std::to_string(subject) + "," + std::to_string(i) + "," +
           std::to_string(x0 + 4 + 2 * i) + "," + std::to_string(y0 + 4 + subject) + ",200\n";
    s += stem + "," + std::to_string(subject) + ",4,48,36,150\n";
  }
  return s;
}

struct Fixture {
  TempDir dir;
  fs::path csv;
  Fixture() {
    fs::create_directories(dir / "pictures");
    write_picture(dir / "pictures" / "a.png", 10, 10);
    write_picture(dir / "pictures" / "b.png", 60, 40);
    write_picture(dir / "c.png", 30, 30);
    std::ofstream(dir / "pictures" / "notes.txt") << "not a picture";
    csv = dir / "fix.csv";
    std::ofstream(csv) << "image,subject,index,x,y,duration_ms\n"
                       << fixation_rows("a", 10, 10) << fixation_rows("b", 60, 40);
  }
};

double json_number_after(const std::string& json, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex(pattern + "(-?[0-9.eE+-]+)"))) return NAN;
  return std::stod(m[1]);
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST(SaliencyFixations, ScoresAFolderAndAFileInOneRun) {
  Fixture f;
  const fs::path out = f.dir / "out";
  RunResult r = run_selective(
      {"saliency", "--image", (f.dir / "pictures").string(), (f.dir / "c.png").string(),
       "--fixations", f.csv.string(), "--out", out.string()},
      f.dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // With --fixations the maps are not written unless asked for.
  EXPECT_EQ(entries(out), (std::vector<std::string>{"fixations.json", "fixations.md"}));
  EXPECT_NE(r.err.find("warning: c: no fixations"), std::string::npos) << r.err;
  for (const char* row : {"\nsaliency ", "\nrg ", "\nedges ", "\ncentre-baseline ", "\nhumans "})
    EXPECT_NE(r.out.find(row), std::string::npos) << row << " in\n" << r.out;
  EXPECT_NE(r.out.find("2 images scored, 1 without fixations"), std::string::npos) << r.out;

  const std::string json = slurp(out / "fixations.json");
  EXPECT_EQ(json_number_after(json, "\"images_scored\": "), 2);
  EXPECT_NE(json.find("\"images_without_fixations\": [\"c\"]"), std::string::npos) << json;
  // The map peaks on the square the observers looked at: well above chance.
  EXPECT_GT(json_number_after(json, "\"saliency\": \\{\"images\": 2, \"auc_judd\": "), 0.8) << json;
  EXPECT_GT(json_number_after(json,
                              "\"saliency\": \\{\"images\": 2, \"auc_judd\": [^,]*, "
                              "\"sauc\": [^,]*, \"nss\": "),
            1.0);
  // Humans: each observer from the other four, all on the same square.
  EXPECT_GT(json_number_after(json,
                              "\"humans\": \\{\"images\": 2, \"auc_judd\": null, \"sauc\": "
                              "null, \"nss\": "),
            2.0);
  const std::string md = slurp(out / "fixations.md");
  EXPECT_NE(md.find("| centre-baseline (floor"), std::string::npos) << md;
  EXPECT_NE(md.find("Without fixations: c"), std::string::npos) << md;

  // The report is not replaced without --force.
  r = run_selective({"saliency", "--image", (f.dir / "pictures").string(), "--fixations",
                     f.csv.string(), "--out", out.string()},
                    f.dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("fixations.json\" exists"), std::string::npos) << r.err;
}

// The rows of fixation_rows with the columns in another order and one more column.
std::string reordered(const std::string& rows) {
  std::string out = "x,y,trial,image,subject,index,duration_ms\n";
  std::istringstream in(rows);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string v; std::getline(fields, v, ',');) f.push_back(v);
    out += f[3] + "," + f[4] + ",7," + f[0] + "," + f[1] + "," + f[2] + "," + f[5] + "\n";
  }
  return out;
}

// The JSON's means, which do not name the file.
std::string means_of(const std::string& json) {
  const size_t from = json.find("\"means\"");
  return json.substr(from, json.find("\"images\": [") - from);
}

TEST(SaliencyFixations, ColumnsInAnyOrderScoreAlike) {
  Fixture f;
  std::ofstream(f.dir / "reordered.csv")
      << reordered(fixation_rows("a", 10, 10) + fixation_rows("b", 60, 40));
  const std::string pics = (f.dir / "pictures").string();
  RunResult r = run_selective({"saliency", "--image", pics, "--fixations", f.csv.string(),
                               "--out", (f.dir / "plain").string(), "--quiet"},
                              f.dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_selective({"saliency", "--image", pics, "--fixations",
                     (f.dir / "reordered.csv").string(), "--out", (f.dir / "reordered").string(),
                     "--quiet"},
                    f.dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string plain = slurp(f.dir / "plain" / "fixations.json");
  EXPECT_EQ(means_of(slurp(f.dir / "reordered" / "fixations.json")), means_of(plain));
  EXPECT_NE(means_of(plain).find("\"saliency\": {\"images\": 2"), std::string::npos) << plain;
}

// A fixation outside its picture (x = 5680 in a 96 px wide one) counts at the edge, as in the
// reference scripts, with one warning line per picture and the count in fixations.json.
TEST(SaliencyFixations, FixationsOutsideAPictureAreWarnedAndCounted) {
  Fixture f;
  const fs::path csv = f.dir / "outside.csv";
  std::ofstream(csv) << "image,subject,index,x,y,duration_ms\n"
                     << fixation_rows("a", 10, 10) << fixation_rows("b", 60, 40)
                     << "a,9,0,5680,12,100\na,9,1,20,72,100\na,9,2,95.9,71.9,100\n";
  const fs::path out = f.dir / "out";
  const RunResult r = run_selective({"saliency", "--image", (f.dir / "pictures").string(),
                                     "--fixations", csv.string(), "--out", out.string()},
                                    f.dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> warnings;
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("warning: ", 0) == 0) warnings.push_back(line);
  ASSERT_EQ(warnings.size(), 1u) << r.err;
  EXPECT_EQ(warnings[0], "warning: " + (f.dir / "pictures" / "a.png").string() +
                             ": 2 of its 28 fixations in " + csv.string() +
                             " are outside its 96x72 pixels, the first at x=5680, y=12 (subject "
                             "9, index 0); they count at the nearest edge pixel");
  const std::string json = slurp(out / "fixations.json");
  EXPECT_EQ(json_number_after(json, "\n  \"fixations_outside\": "), 2) << json;
  EXPECT_EQ(json_number_after(json, "\"image\": \"a\", [^\n]*\"fixations_outside\": "), 2) << json;
  EXPECT_EQ(json_number_after(json, "\"image\": \"b\", [^\n]*\"fixations_outside\": "), 0) << json;
  EXPECT_NE(r.out.find("fixations outside their pictures: 2"), std::string::npos) << r.out;
}

TEST(SaliencyFixations, MapsAndStemsChooseWhatIsWrittenAndScored) {
  Fixture f;
  const fs::path out = f.dir / "out";
  RunResult r = run_selective(
      {"saliency", "--image", (f.dir / "pictures").string(), "--stems", "b", "--fixations",
       f.csv.string(), "--maps", "saliency", "--out", out.string(), "--quiet"},
      f.dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(entries(out),
            (std::vector<std::string>{"b.saliency.exr", "b.saliency.json", "b.saliency.png",
                                      "fixations.json", "fixations.md"}));
  EXPECT_EQ(json_number_after(slurp(out / "fixations.json"), "\"images_scored\": "), 1);
  // Without --fixations every map is written, for each picture of the folder.
  const fs::path all = f.dir / "all";
  r = run_selective(
      {"saliency", "--image", (f.dir / "pictures").string(), "--out", all.string(), "--quiet"},
      f.dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> names = entries(all);
  EXPECT_EQ(std::count(names.begin(), names.end(), "a.edges.exr"), 1);
  EXPECT_EQ(std::count(names.begin(), names.end(), "b.saliency.json"), 1);
}

TEST(SaliencyFixations, BadInputExitsTwoWithOneLine) {
  Fixture f;
  std::ofstream(f.dir / "bad.csv") << "image,subject,index,x,y,duration_ms\na,0,0,1,2,3\n"
                                   << "a,0,1,abc,2,3\n";
  std::ofstream(f.dir / "noheader.csv") << "a,0,0,1,2,3\n";
  std::ofstream(f.dir / "other.csv") << "image,subject,index,x,y,duration_ms\nzzz,0,0,1,2,3\n";
  std::ofstream(f.dir / "scene.json") << "{}";
  const std::string pics = (f.dir / "pictures").string(), out = (f.dir / "out").string();
  const std::string bad = (f.dir / "bad.csv").string();
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{"--image", pics, "--fixations", bad}, bad + ":3: x: expected a number, got \"abc\""},
      {{"--image", pics, "--fixations", (f.dir / "noheader.csv").string()},
       "noheader.csv:1: expected the header"},
      {{"--image", pics, "--fixations", (f.dir / "missing.csv").string()},
       "missing.csv:1: cannot be read"},
      {{"--image", pics, "--fixations", (f.dir / "other.csv").string()},
       "has no fixations on any of the 2 pictures"},
      {{"--image", pics, "--maps", "some"}, "--maps: expected all, saliency or none"},
      {{"--image", pics, "--maps", "none"}, "--maps none writes nothing without --fixations"},
      {{"--image", pics, "--stems", "5-2"}, "--stems: range \"5-2\" ends before it starts"},
      {{"--image", pics, "--stems", "a,,b"}, "--stems: expected names or ranges"},
      {{"--image", pics, "--stems", "zz"}, "--stems zz: none of the 2 pictures"},
      {{"--image", pics, "--skip-first-fixation"}, "--skip-first-fixation needs --fixations"},
      {{"--image", pics, "--fixations", f.csv.string(), "--fixation-sigma", "0"},
       "--fixation-sigma: expected"},
      {{"--image", (f.dir / "empty").string()}, "no such file"},
      {{(f.dir / "scene.json").string(), "--fixations", f.csv.string()},
       "--fixations applies to --image"},
  };
  fs::create_directories(f.dir / "nothing");
  for (const Case& c : cases) {
    std::vector<std::string> args = {"saliency"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.insert(args.end(), {"--out", out});
    const RunResult r = run_selective(args, f.dir.path());
    EXPECT_EQ(r.exit_code, 2) << c.expected << ": " << r.err;  // a missing picture too
    EXPECT_EQ(r.err_lines(), 1u) << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos)
        << "expected \"" << c.expected << "\" in: " << r.err;
    EXPECT_FALSE(fs::exists(f.dir / "out" / "fixations.json")) << c.expected;
  }
  const RunResult r = run_selective(
      {"saliency", "--image", (f.dir / "nothing").string(), "--out", out}, f.dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no .jpg, .jpeg, .png, .exr or .hdr files in the folder"), std::string::npos)
      << r.err;
}
