// The command line's conventions, run as a user would: frame numbers in names, --resume against
// the recorded settings, every input checked before any output, one --out rule, exit code 2 with
// "file: reason" for bad input, messages that say what to do, and the summary and progress
// lines. Every subcommand meets every kind of bad input (missing, wrong kind, empty, truncated,
// bad value, unknown option) and must exit 2 with one line naming the culprit and leave
// nothing on disk.
#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "core/image.h"
#include "core/image_io.h"

namespace fs = std::filesystem;
using namespace sel::test;

namespace {

// A picture with detail (so a cut-short PNG loses real rows), written as a PNG.
void write_picture(const fs::path& p, int w = 64, int h = 48) {
  sel::ImageRGB img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.pixels[size_t(y) * size_t(w) + size_t(x)] =
          sel::vec3(float((x * 37 + y * 11) % 64) / 63.f, float((x * y) % 29) / 28.f,
                    float((x + 3 * y) % 17) / 16.f);
  sel::write_png(p.string(), img);
}

// The first half of a file's bytes, as a download or copy cut short leaves it.
void truncate_copy(const fs::path& from, const fs::path& to) {
  const std::string bytes = slurp(from);
  std::ofstream(to, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
}

}  // namespace

// An animation's frame always carries its number, however it was chosen: frames rendered one
// at a time never overwrite each other, and --resume never takes one for another.
TEST(Conventions, AnAnimationsFrameAlwaysGetsItsNumber) {
  TempDir dir("numbers");
  const fs::path scene = write_scene(dir, "anim.json", 3);
  for (const char* f : {"1", "2"}) {
    const RunResult r = run_selective({"render", scene.string(), "--frame", f, "--spp", "1",
                                       "--quiet", "--out", (dir / "fr").string() + "/"},
                                      dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_TRUE(fs::exists(dir / "fr" / "anim.0001.exr"));
  EXPECT_TRUE(fs::exists(dir / "fr" / "anim.0002.exr"));
  EXPECT_FALSE(fs::exists(dir / "fr" / "anim.exr"));
  // --resume of frame 0 renders it: the other frames' files are not its.
  const RunResult r = run_selective({"render", scene.string(), "--frame", "0", "--spp", "1",
                                     "--resume", "--out", (dir / "fr").string() + "/"},
                                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("skipped"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir / "fr" / "anim.0000.exr"));
  // A still keeps its plain name.
  const fs::path still = write_scene(dir, "still.json", 1);
  ASSERT_EQ(run_selective({"render", still.string(), "--frame", "0", "--spp", "1", "--quiet",
                           "--out", (dir / "st").string() + "/"},
                          dir.path())
                .exit_code,
            0);
  EXPECT_TRUE(fs::exists(dir / "st" / "still.exr"));
}

// A frame is complete for --resume only if it was rendered with these settings; one made
// otherwise is refused with the differences named (and kept), or rendered again with --force.
TEST(Conventions, ResumeComparesTheRecordedSettings) {
  TempDir dir("resume");
  const fs::path scene = write_scene(dir, "anim.json", 3);
  const std::string out = (dir / "fr").string() + "/";
  const std::vector<std::string> base = {"render", scene.string(), "--frames", "0-1", "--spp",
                                         "1",      "--quiet",      "--out",    out};
  std::vector<std::string> args = base;
  args.insert(args.end(), {"--width", "16", "--height", "12"});
  ASSERT_EQ(run_selective(args, dir.path()).exit_code, 0);
  const std::string stats0 = slurp(dir / "fr" / "anim.0000.stats.json");
  EXPECT_NE(stats0.find("\"settings\": \"scene="), std::string::npos) << stats0;

  // The same settings: both frames skipped, a third rendered.
  std::vector<std::string> same = {"render", scene.string(), "--frames", "0-2", "--spp", "1",
                                   "--out",  out,            "--width",  "16",   "--height",
                                   "12",     "--resume"};
  RunResult r = run_selective(same, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("2 complete frames skipped"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "fr" / "anim.0000.stats.json"), stats0);

  // Another size: refused before any work, naming the file and the difference.
  args = base;
  args.insert(args.end(), {"--width", "8", "--height", "6", "--resume"});
  r = run_selective(args, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("anim.0000.stats.json: width 16, now 8; height 12, now 6"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "fr" / "anim.0000.stats.json"), stats0);

  // Another seed or sample count is a difference too; so is the scene's content.
  args = base;
  args.insert(args.end(), {"--width", "16", "--height", "12", "--seed", "5", "--resume"});
  r = run_selective(args, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("seed 0, now 5"), std::string::npos) << r.err;
  std::string text = slurp(scene);
  text.replace(text.find("[10, 10, 10]"), 12, "[20, 20, 20]");  // a brighter lamp
  std::ofstream(scene) << text;
  args = base;
  args.insert(args.end(), {"--width", "16", "--height", "12", "--resume"});
  r = run_selective(args, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("scene "), std::string::npos) << r.err;

  // --force renders the frames made otherwise again.
  args.push_back("--force");
  r = run_selective(args, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(slurp(dir / "fr" / "anim.0000.stats.json"), stats0);
}

// bench and pairs load and check every scene before any work: a bad one named last leaves
// nothing behind (no report without it, no experiment without its pair).
TEST(Conventions, MultiSceneCommandsCheckEverySceneFirst) {
  TempDir dir("multi");
  const fs::path good = write_scene(dir, "good.json", 1);
  std::ofstream(dir / "bad.json") << "{ \"render\": ";
  for (const char* command : {"bench", "pairs"}) {
    SCOPED_TRACE(command);
    const fs::path out = dir / (std::string(command) + "-out");
    const RunResult r = run_selective({command, good.string(), (dir / "bad.json").string(),
                                       "--out", out.string(), "--width", "16", "--height", "16"},
                                      dir.path());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.first_err_line().find("bad.json:1:"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "work was done before the bad scene was found";
  }
}

// One --out rule: render and farm name the frame's files (a .exr or .png name, a # pattern or a
// folder); every other command's --out is a folder, and a file-like name is refused.
TEST(Conventions, OutIsAFolderExceptForRenderAndFarm) {
  TempDir dir("out-rule");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  write_picture(dir / "a.png");
  const std::vector<std::vector<std::string>> refused = {
      {"saliency", "--image", (dir / "a.png").string(), "--out", "x.exr"},
      {"snapshot", scene.string(), "--out", "f.####.exr"},
      {"bench", scene.string(), "--out", "report.md"},
      {"pairs", scene.string(), "--out", "pairs.json"},
  };
  for (const std::vector<std::string>& args : refused) {
    SCOPED_TRACE(args[0]);
    const RunResult r = run_selective(args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.first_err_line().find("--out: names the folder"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / args.back())) << args.back();
  }
  // render --out x.png: the base the frame's files share.
  const RunResult r = run_selective(
      {"render", scene.string(), "--spp", "1", "--quiet", "--out", (dir / "x.png").string()},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"x.exr", "x.png", "x.spp.png", "x.stats.json"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const RunResult jpg = run_selective(
      {"render", scene.string(), "--spp", "1", "--out", (dir / "y.jpg").string()}, dir.path());
  EXPECT_EQ(jpg.exit_code, 2) << jpg.err;
  EXPECT_NE(jpg.err.find("ends in .exr, .png or no extension"), std::string::npos) << jpg.err;
}

// Bad pictures: every input, a picture cut short included, is checked before any output.
TEST(Conventions, PicturesAreCheckedBeforeAnyOutput) {
  TempDir dir("pictures");
  write_picture(dir / "a.png");
  std::ofstream(dir / "notes.txt") << "not a picture";
  const fs::path out = dir / "maps";
  RunResult r = run_selective({"saliency", "--image", (dir / "a.png").string(),
                               (dir / "notes.txt").string(), "--out", out.string()},
                              dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.first_err_line().find("notes.txt"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "maps were written before the bad picture was found";

  // A folder with an empty picture: refused before any output.
  fs::create_directories(dir / "folder");
  write_picture(dir / "folder" / "a.png");
  std::ofstream(dir / "folder" / "b.png");
  r = run_selective({"saliency", "--image", (dir / "folder").string(), "--out", out.string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.first_err_line().find("b.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  // A picture cut short is found too: every picture is decoded before the first map.
  fs::remove(dir / "folder" / "b.png");
  write_picture(dir / "full.png", 256, 256);
  truncate_copy(dir / "full.png", dir / "folder" / "c.png");
  r = run_selective({"saliency", "--image", (dir / "folder").string(), "--out", out.string(),
                     "--maps", "saliency"},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
  EXPECT_NE(r.first_err_line().find("c.png"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  // compare: a missing image is bad input (2), and an unwritable --json is found before the
  // metrics are printed.
  r = run_selective({"compare", (dir / "nosuch.exr").string(), (dir / "a.png").string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("nosuch.exr"), std::string::npos) << r.err;
  r = run_selective({"compare", (dir / "a.png").string(), (dir / "a.png").string(), "--json",
                     (dir / "nodir" / "x.json").string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("--json: the folder"), std::string::npos) << r.err;
}

// Messages that say what to do: what a file given as a scene is, the command on every error,
// the nearest name for a slip, and help for one command.
TEST(Conventions, MessagesSayWhatToDo) {
  TempDir dir("messages");
  write_picture(dir / "scene.png");
  RunResult r = run_selective({"render", (dir / "scene.png").string()}, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.first_err_line().rfind("selective render: " + (dir / "scene.png").string() +
                                         ": not a scene (it is a PNG image)",
                                     0),
            0u)
      << r.err;
  EXPECT_NE(r.err.find(".json scene, an .obj mesh, or a .gltf or .glb file"), std::string::npos);
  std::ofstream(dir / "broken.json") << "{ \"render\": [ }";
  r = run_selective({"info", (dir / "broken.json").string()}, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.first_err_line().rfind("selective info: " + (dir / "broken.json").string() + ":1:",
                                     0),
            0u)
      << r.err;
  r = run_selective({"rendr"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("did you mean \"render\"?"), std::string::npos) << r.err;
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  r = run_selective({"render", scene.string(), "--outt", "x"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown option \"--outt\" (did you mean \"--out\"?)"), std::string::npos)
      << r.err;
  r = run_selective({"help", "render"}, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("usage: selective render SCENE", 0), 0u) << r.out;
  r = run_selective({"help", "rendr"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("did you mean \"render\"?"), std::string::npos) << r.err;
}

// --spp alone asks for uniform sampling: the summary says so, and a selective option with it
// is refused without talking of a --mode that was never given.
TEST(Conventions, SppAloneIsUniformAndSaysSo) {
  TempDir dir("spp");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  RunResult r = run_selective({"render", scene.string(), "--spp", "4", "--out",
                               (dir / "u.exr").string()},
                              dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find(", uniform 4 spp"), std::string::npos) << r.err;
  const std::string stats = slurp(dir / "u.stats.json");
  EXPECT_EQ(json_value(stats, "spp"), 4);
  EXPECT_EQ(json_value(stats, "spp_png_white"), 4);  // every pixel white
  r = run_selective({"render", scene.string(), "--adaptive", "--spp", "4"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.find("--mode"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--spp asks for uniform sampling"), std::string::npos) << r.err;
}

// snapshot takes --frames as render and saliency do; bench and pairs share one size range.
TEST(Conventions, SnapshotFramesAndSizeLimitsAgree) {
  TempDir dir("consistent");
  const fs::path scene = write_scene(dir, "anim.json", 3);
  const RunResult r = run_selective({"snapshot", scene.string(), "--frames", "1-2", "--width", "8",
                                     "--height", "6", "--quiet", "--out", (dir / "s").string()},
                                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "s" / "anim.0001.preview.exr"));
  EXPECT_TRUE(fs::exists(dir / "s" / "anim.0002.visibility.json"));
  EXPECT_FALSE(fs::exists(dir / "s" / "anim.0000.preview.exr"));
  for (const char* command : {"bench", "pairs"}) {
    const RunResult big = run_selective(
        {command, scene.string(), "--out", (dir / "o").string(), "--width", "20000"}, dir.path());
    EXPECT_EQ(big.exit_code, 2);
    EXPECT_NE(big.err.find("--width: expected an integer from 16 to 16384"), std::string::npos)
        << command << ": " << big.err;
  }
}

// ---- every subcommand against every kind of bad input -----------------------------------------

struct BadInput {
  const char* label;
  std::vector<std::string> args;  // MISSING, WRONG, EMPTY, CUT, GOOD and OUT are replaced
  const char* culprit;            // what the one line must name
};

void PrintTo(const BadInput& c, std::ostream* os) { *os << c.label; }

class BadInputs : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputs, ExitTwoNameTheCulpritAndLeaveNothing) {
  const BadInput& c = GetParam();
  TempDir dir("bad-input");
  const fs::path scene = write_scene(dir, "good.json", 1);
  write_picture(dir / "good.png");
  write_picture(dir / "full.png", 256, 256);
  std::ofstream(dir / "empty.json");
  std::ofstream(dir / "empty.png");
  std::ofstream(dir / "answers.csv") << "participant,pair,chose\n";
  const bool picture = c.args[0] == "compare" || (c.args.size() > 1 && c.args[1] == "--image");
  const bool answers = c.args[0] == "analyze";
  std::vector<std::string> args;
  for (const std::string& a : c.args) {
    if (a == "MISSING")
      args.push_back((dir / (picture ? "missing.png" : answers ? "missing.csv" : "missing.json"))
                         .string());
    else if (a == "WRONG")  // a picture for a scene, a scene for a picture
      args.push_back(((picture ? scene : dir / "good.png")).string());
    else if (a == "EMPTY")
      args.push_back((dir / (picture ? "empty.png" : "empty.json")).string());
    else if (a == "CUT") {
      if (picture) {
        truncate_copy(dir / "full.png", dir / "cut.png");
        args.push_back((dir / "cut.png").string());
      } else {
        truncate_copy(scene, dir / "cut.json");
        args.push_back((dir / "cut.json").string());
      }
    } else if (a == "GOOD")
      args.push_back(picture ? (dir / "good.png").string() : scene.string());
    else if (a == "OUT")
      args.push_back((dir / "out").string() + (c.args[0] == "render" ? "/x.exr" : ""));
    else
      args.push_back(a);
  }
  const RunResult r = run_selective(args, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
  const std::string line = r.first_err_line();
  EXPECT_EQ(line.rfind("selective " + c.args[0] + ": ", 0), 0u) << r.err;
  EXPECT_NE(line.find(c.culprit), std::string::npos) << "expected " << c.culprit << " in: " << r.err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "the command made its output folder";
  EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << r.err;
}

std::vector<BadInput> bad_inputs() {
  std::vector<BadInput> cases;
  // The commands that read a scene, with what makes each run short.
  const std::vector<std::vector<std::string>> scene_commands = {
      {"render", "SCENE", "--spp", "1", "--out", "OUT"},
      {"info", "SCENE"},
      {"snapshot", "SCENE", "--out", "OUT"},
      {"saliency", "SCENE", "--out", "OUT"},
      {"bench", "SCENE", "--out", "OUT", "--width", "16", "--height", "16"},
      {"pairs", "SCENE", "--out", "OUT", "--width", "16", "--height", "16"},
      {"farm", "SCENE", "--out", "OUT", "--dry-run"},
  };
  static std::deque<std::string> labels;  // BadInput keeps const char*: a deque never moves them
  const auto add = [&](const std::string& label, std::vector<std::string> args,
                       const char* culprit) {
    labels.push_back(label);
    cases.push_back({labels.back().c_str(), std::move(args), culprit});
  };
  for (const std::vector<std::string>& base : scene_commands) {
    const std::string& cmd = base[0];
    const auto with = [&](const std::string& scene) {
      std::vector<std::string> a = base;
      for (std::string& x : a)
        if (x == "SCENE") x = scene;
      return a;
    };
    add(cmd + "_missing", with("MISSING"), "missing.json");
    add(cmd + "_wrong_kind", with("WRONG"), "not a scene (it is a PNG image)");
    add(cmd + "_empty", with("EMPTY"), "empty.json");
    add(cmd + "_truncated", with("CUT"), "cut.json:");
    std::vector<std::string> bad_value = with("GOOD");
    bad_value.insert(bad_value.end(), {"--max-depth", "-1"});
    if (cmd == "info") bad_value = {"info", "GOOD", "--fov", "200"};
    if (cmd == "bench" || cmd == "pairs") bad_value = with("GOOD"), bad_value[bad_value.size() - 1] = "8";
    if (cmd == "snapshot") bad_value = {"snapshot", "GOOD", "--out", "OUT", "--lights", "0"};
    if (cmd == "saliency") bad_value = {"saliency", "GOOD", "--out", "OUT", "--blur", "-1"};
    if (cmd == "farm") bad_value = {"farm", "GOOD", "--out", "OUT", "--chunk", "0", "--dry-run"};
    add(cmd + "_bad_value", bad_value,
        cmd == "info"       ? "--fov"
        : cmd == "snapshot" ? "--lights"
        : cmd == "saliency" ? "--blur"
        : cmd == "farm"     ? "--chunk"
        : cmd == "bench" || cmd == "pairs" ? "--height"
                                           : "--max-depth");
    std::vector<std::string> unknown = with("GOOD");
    unknown.push_back("--bogus-option");
    add(cmd + "_unknown_option", unknown, "--bogus-option");
  }
  // The commands that read pictures.
  for (const char* input : {"MISSING", "WRONG", "EMPTY", "CUT"}) {
    const std::string kind = input == std::string("MISSING") ? "missing.png"
                             : input == std::string("WRONG") ? "good.json"
                             : input == std::string("EMPTY") ? "empty.png"
                                                             : "cut.png";
    labels.push_back(kind);
    const char* culprit = labels.back().c_str();
    add("saliency_image_" + std::string(input), {"saliency", "--image", input, "--out", "OUT"},
        culprit);
    add("compare_" + std::string(input), {"compare", input, "GOOD"}, culprit);
  }
  add("saliency_image_bad_value",
      {"saliency", "--image", "GOOD", "--out", "OUT", "--calibration", "0"}, "--calibration");
  add("saliency_image_unknown_option",
      {"saliency", "--image", "GOOD", "--out", "OUT", "--bogus-option"}, "--bogus-option");
  add("compare_bad_value", {"compare", "GOOD", "GOOD", "--epsilon", "-1"}, "--epsilon");
  add("compare_unknown_option", {"compare", "GOOD", "GOOD", "--bogus-option"}, "--bogus-option");
  // analyze reads answer files.
  add("analyze_missing", {"analyze", "MISSING", "--manifest", "MISSING", "--out", "OUT"},
      "missing.csv");
  add("analyze_unknown_option", {"analyze", "answers.csv", "--bogus-option"}, "--bogus-option");
  // ... and a manifest: empty, a picture, cut short; and a bad level.
  add("analyze_manifest_empty", {"analyze", "answers.csv", "--manifest", "EMPTY", "--out", "OUT"},
      "empty.json");
  add("analyze_manifest_wrong_kind",
      {"analyze", "answers.csv", "--manifest", "WRONG", "--out", "OUT"}, "good.png");
  add("analyze_manifest_truncated",
      {"analyze", "answers.csv", "--manifest", "CUT", "--out", "OUT"}, "cut.json:");
  add("analyze_bad_value",
      {"analyze", "answers.csv", "--manifest", "GOOD", "--out", "OUT", "--alpha", "2"},
      "--alpha");
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInputs, ::testing::ValuesIn(bad_inputs()),
                         [](const ::testing::TestParamInfo<BadInput>& i) {
                           return std::string(i.param.label);
                         });
