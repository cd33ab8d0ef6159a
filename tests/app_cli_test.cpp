// The selective program as a user meets it: exit codes, the one-line messages of bad command
// lines and scene files, and the files a render leaves behind. Runs the real binary
// (SELECTIVE_EXE) with posix_spawn, capturing stdout and stderr into files.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "eval/image_metrics.h"
#include "cli_harness.h"
#include "gltf_samples.h"

namespace fs = std::filesystem;
using namespace sel::test;  // the harness: TempDir, run_selective, tiny_scene, ...

// ---- bad command lines ----------------------------------------------------------------------

struct BadCase {
  const char* label;
  // "SCENE" is replaced by a valid scene, "OUT" by a file in a fresh folder for render (whose
  // --out names the frame's files) and by the fresh folder itself for the others.
  std::vector<std::string> args;
  const char* expected;           // substring of the single stderr line
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.label; }

class BadCommandLine : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadCommandLine, ExitsTwoWithOneLine) {
  const BadCase& c = GetParam();
  TempDir dir("bad");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const fs::path out = dir / "out";
  std::vector<std::string> args;
  const bool file_out = c.args[0] == "render" || c.args[0] == "farm";
  for (const std::string& a : c.args)
    args.push_back(a == "SCENE" ? scene.string()
                   : a == "OUT" ? (file_out ? out / "x.exr" : out / "x").string()
                                : a);
  const RunResult r = run_selective(args, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
  EXPECT_NE(r.first_err_line().find(c.expected), std::string::npos)
      << "expected \"" << c.expected << "\" in: " << r.err;
  EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << r.err;
  // Nothing rendered, nothing written.
  EXPECT_TRUE(entries(out).empty());
  EXPECT_FALSE(fs::exists(dir / "out" / "tiny.exr"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadCommandLine,
    ::testing::Values(
        BadCase{"unknown_option",
                {"render", "SCENE", "--bogus"},
                "selective render: unknown option \"--bogus\""},
        BadCase{"frames_reversed",
                {"render", "SCENE", "--frames", "5-2"},
                "--frames: expected FIRST-LAST with FIRST <= LAST, got \"5-2\""},
        BadCase{"spp_zero",
                {"render", "SCENE", "--spp", "0"},
                "selective render: --spp: expected an integer from 1 to 65536, got \"0\""},
        BadCase{"spp_text",
                {"render", "SCENE", "--spp", "abc"},
                "selective render: --spp: expected an integer from 1 to 65536, got \"abc\""},
        BadCase{"spp_too_many",
                {"render", "SCENE", "--spp", "65537"},
                "--spp: expected an integer from 1 to 65536"},
        BadCase{"spp_no_value", {"render", "SCENE", "--spp"}, "--spp: missing value"},
        BadCase{"width_zero",
                {"render", "SCENE", "--width", "0"},
                "--width: expected an integer from 1 to 16384, got \"0\""},
        BadCase{"threads_negative",
                {"render", "SCENE", "--threads", "-1"},
                "--threads: expected an integer from 0 to 1024, got \"-1\""},
        BadCase{"depth_too_deep",
                {"render", "SCENE", "--max-depth", "2000"},
                "--max-depth: expected an integer from 0 to 1024"},
        BadCase{"frame_and_frames",
                {"render", "SCENE", "--frame", "0", "--frames", "0-0"},
                "--frame and --frames cannot be used together"},
        BadCase{"frames_past_end",
                {"render", "SCENE", "--frames", "0-9"},
                "--frames: expected frames from 0 to 0 (the scene has 1 frame), got \"0-9\""},
        BadCase{"frame_past_end",
                {"render", "SCENE", "--frame", "1"},
                "--frame: expected a frame from 0 to 0"},
        BadCase{"fov_out_of_range",
                {"render", "SCENE", "--fov", "180"},
                "--fov: expected a number greater than 0 and less than 180"},
        BadCase{"eye_malformed",
                {"render", "SCENE", "--eye", "1,2"},
                "--eye: expected three numbers X,Y,Z, got \"1,2\""},
        BadCase{"out_unwritable",
                {"render", "SCENE", "--out", "/proc/forbidden/x.exr"},
                "/proc/forbidden"},
        BadCase{"out_jpg", {"render", "SCENE", "--out", "OUT.jpg"}, "ends in .exr, .png or no extension"},
        BadCase{"missing_scene_file",
                {"render", "/nonexistent/dir/scene.json", "--out", "OUT"},
                "/nonexistent/dir/scene.json"},
        BadCase{"no_scene", {"render", "--spp", "4"}, "selective render: missing SCENE"},
        BadCase{"two_scenes", {"render", "SCENE", "SCENE"}, "expected one SCENE"},
        BadCase{"selective_with_spp",
                {"render", "SCENE", "--mode", "selective", "--spp", "4"},
                "--spp: applies to --mode uniform"},
        BadCase{"uniform_with_min_spp",
                {"render", "SCENE", "--spp", "4", "--min-spp", "2"},
                "--min-spp: applies to selective sampling, but --spp asks for uniform sampling"},
        BadCase{"min_spp_zero",
                {"render", "SCENE", "--min-spp", "0"},
                "--min-spp: expected an integer from 1 to 255, got \"0\""},
        BadCase{"max_below_min",
                {"render", "SCENE", "--min-spp", "8", "--max-spp", "4"},
                "--max-spp: expected at least --min-spp (8), got 4"},
        BadCase{"mean_above_max",
                {"render", "SCENE", "--mean-spp", "40"},
                "--mean-spp: expected a mean from 1 to 16 (--min-spp to --max-spp), got 40"},
        BadCase{"adaptive_with_curve",
                {"render", "SCENE", "--adaptive", "--curve", "sqrt"},
                "--curve: applies to --allocation paper"},
        BadCase{"default_with_smooth",
                {"render", "SCENE", "--smooth", "2"},
                "--smooth: applies to --allocation paper"},
        BadCase{"allocation_unknown",
                {"render", "SCENE", "--allocation", "greedy"},
                "--allocation: expected adaptive or paper, got \"greedy\""},
        BadCase{"allocation_paper_adaptive",
                {"render", "SCENE", "--allocation", "paper", "--adaptive"},
                "--adaptive: contradicts --allocation paper"},
        BadCase{"allocation_uniform",
                {"render", "SCENE", "--allocation", "paper", "--spp", "4"},
                "--allocation: applies to selective sampling, but --spp asks for uniform sampling"},
        BadCase{"adaptive_uniform",
                {"render", "SCENE", "--adaptive", "--spp", "4"},
                "--adaptive: applies to selective sampling, but --spp asks for uniform sampling"},
        BadCase{"adaptive_mean_above_max",
                {"render", "SCENE", "--adaptive", "--max-spp", "8", "--mean-spp", "9"},
                "--mean-spp: expected a mean from 1 to 8 (--min-spp to --max-spp), got 9"},
        BadCase{"frames_backwards",
                {"render", "SCENE", "--frames", "5-2"},
                "--frames: expected FIRST-LAST"},
        BadCase{"map_missing", {"render", "SCENE", "--map", "nowhere.exr"}, "--map:"},
        BadCase{"max_jump_negative",
                {"render", "SCENE", "--allocation", "paper", "--max-jump", "-1"},
                "--max-jump: expected an integer from 0 to 255"},
        BadCase{"render_unknown_channel",
                {"render", "SCENE", "--channels", "rg,smell"},
                "--channels: unknown channel \"smell\""},
        BadCase{
            "pairs_test_unknown",
            {"pairs", "SCENE", "--out", "OUT", "--test", "nlm"},
            "--test: expected uniform:N, paper or adaptive:M (each optionally +dn), got \"nlm\""},
        BadCase{"pairs_reference_spp",
                {"pairs", "SCENE", "--out", "OUT", "--reference", "uniform:0"},
                "--reference: expected an integer from 1 to 255"},
        BadCase{"mode_unknown",
                {"render", "SCENE", "--mode", "fast"},
                "--mode: expected uniform or selective, got \"fast\""},
        BadCase{"info_unknown_option",
                {"info", "SCENE", "--spp", "4"},
                "selective info: unknown option \"--spp\""},
        BadCase{"unknown_command", {"frobnicate"}, "selective: unknown command \"frobnicate\""},
        BadCase{"snapshot_visibility",
                {"snapshot", "SCENE", "--visibility", "fast"},
                "--visibility: expected histogram or queries, got \"fast\""},
        BadCase{"snapshot_frame_past_end",
                {"snapshot", "SCENE", "--frame", "5"},
                "--frame: expected a frame from 0 to 0 (the scene has 1 frame)"},
        BadCase{"snapshot_lights_zero",
                {"snapshot", "SCENE", "--lights", "0"},
                "--lights: expected an integer from 1 to 64, got \"0\""},
        BadCase{"snapshot_shading",
                {"snapshot", "SCENE", "--shading", "quarter"},
                "--shading: expected half or full, got \"quarter\""},
        BadCase{"snapshot_ambient_negative",
                {"snapshot", "SCENE", "--ambient", "-0.5"},
                "--ambient: expected a number from 0 to less than 100, got \"-0.5\""},
        BadCase{"saliency_no_scene",
                {"saliency"},
                "missing SCENE (a .json scene, an .obj file or a .gltf/.glb file) or --image FILE"},
        BadCase{"saliency_channel",
                {"saliency", "SCENE", "--channels", "rg,colour"},
                "--channels: unknown channel \"colour\""},
        BadCase{"saliency_weight_negative",
                {"saliency", "SCENE", "--weights", "edges=-1"},
                "--weights edges=-1: expected a number from 0"},
        BadCase{"saliency_weight_outside_channels",
                {"saliency", "SCENE", "--channels", "rg", "--weights", "edges=2"},
                "--weights: edges has a weight but is not in --channels"},
        BadCase{"saliency_all_zero",
                {"saliency", "SCENE", "--weights",
                 "rg=0,by=0,luminance=0,edges=0,spectral=0,"
                 "motion=0,depth=0,habituation=0,centre=0"},
                "every channel has weight 0"},
        BadCase{"saliency_opponency",
                {"saliency", "SCENE", "--opponency", "hering"},
                "--opponency: expected itti or printed, got \"hering\""},
        BadCase{"saliency_normalization",
                {"saliency", "SCENE", "--normalization", "l2"},
                "--normalization: expected max or itti, got \"l2\""},
        BadCase{"render_combination",
                {"render", "SCENE", "--combination", "product"},
                "--combination: expected mean or modulate, got \"product\""},
        BadCase{"saliency_habituation_zero",
                {"saliency", "SCENE", "--habituation-h", "0"},
                "--habituation-h: expected a number"},
        BadCase{"saliency_frame_past_end",
                {"saliency", "SCENE", "--frame", "3"},
                "--frame: expected a frame from 0 to 0 (the scene has 1 frame), got \"3\""},
        BadCase{"saliency_image_and_scene",
                {"saliency", "SCENE", "--image", "x.png"},
                "give a SCENE or --image FILE, not both"},
        BadCase{"compare_one_file", {"compare", "a.exr"}, "expected IMAGE and REFERENCE, got 1"},
        BadCase{"compare_epsilon",
                {"compare", "a.exr", "b.exr", "--epsilon", "0"},
                "--epsilon: expected a number"},
        BadCase{"bench_no_out", {"bench", "SCENE"}, "--out DIR is required"},
        BadCase{"bench_curve",
                {"bench", "SCENE", "--out", "OUT", "--curve", "cubic"},
                "--curve: expected linear or sqrt"},
        BadCase{"bench_budget_max",
                {"bench", "SCENE", "--out", "OUT", "--budget-max-spp", "4"},
                "--budget-max-spp"},
        BadCase{"render_curve",
                {"render", "SCENE", "--allocation", "paper", "--curve", "log"},
                "--curve: expected linear or sqrt"},
        BadCase{"render_curve_uniform",
                {"render", "SCENE", "--mode", "uniform", "--curve", "sqrt"},
                "--curve: applies to selective sampling, not to --mode uniform"},
        BadCase{"saliency_model",
                {"saliency", "SCENE", "--model", "itti"},
                "--model: expected attention or classic"},
        BadCase{"saliency_classic_blur",
                {"saliency", "SCENE", "--model", "classic", "--blur", "1"},
                "--blur applies to --model attention"},
        BadCase{"saliency_classic_centre",
                {"saliency", "SCENE", "--model", "classic", "--weights", "centre=1"},
                "centre is a channel of the attention model"},
        BadCase{
            "saliency_calibration", {"saliency", "SCENE", "--calibration", "0"}, "--calibration"},
        BadCase{
            "saliency_competition", {"saliency", "SCENE", "--competition", "21"}, "--competition"},
        BadCase{"saliency_pooling",
                {"saliency", "SCENE", "--object-pooling", "1.5"},
                "--object-pooling"},
        BadCase{"bench_no_scene", {"bench", "--out", "OUT"}, "missing SCENE"},
        BadCase{"bench_reference_spp",
                {"bench", "SCENE", "--out", "OUT", "--reference-spp", "8"},
                "--reference-spp"},
        BadCase{"bench_missing_scene",
                {"bench", "nowhere.json", "--out", "OUT"},
                "nowhere.json: file not found"},
        BadCase{"bench_out_unwritable",
                {"bench", "SCENE", "--out", "/proc/selective-bench"},
                "/proc/selective-bench"},
        BadCase{"pairs_no_scene", {"pairs", "--out", "OUT"}, "missing SCENE"},
        BadCase{"pairs_no_out", {"pairs", "SCENE"}, "--out DIR is required"},
        BadCase{"pairs_frames_backwards",
                {"pairs", "SCENE", "--out", "OUT", "--frames", "5-2"},
                "--frames"},
        BadCase{"pairs_display_larger",
                {"pairs", "SCENE", "--out", "OUT", "--width", "32", "--display-width", "64"},
                "--display-width"},
        BadCase{"analyze_no_answers", {"analyze", "--manifest", "m.json"}, "missing ANSWERS.csv"},
        BadCase{"analyze_no_manifest", {"analyze", "a.csv"}, "--manifest FILE is required"},
        BadCase{"analyze_missing_manifest",
                {"analyze", "a.csv", "--manifest", "nowhere.json"},
                "nowhere.json: cannot be read"},
        BadCase{"analyze_alpha",
                {"analyze", "a.csv", "--manifest", "m.json", "--alpha", "1"},
                "--alpha"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.label); });

TEST(Cli, NoArgumentsIsUsageOnStderr) {
  TempDir dir("noargs");
  const RunResult r = run_selective({}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("usage: selective COMMAND"), std::string::npos) << r.err;
}

TEST(Cli, HelpAndVersion) {
  TempDir dir("help");
  RunResult r = run_selective({"--help"}, dir.path());
  EXPECT_EQ(r.exit_code, 0);
  for (const char* cmd :
       {"render", "info", "snapshot", "saliency", "compare", "bench", "pairs", "analyze"})
    EXPECT_NE(r.out.find(std::string("  ") + cmd + " "), std::string::npos) << cmd;

  r = run_selective({"render", "--help"}, dir.path());
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const char* opt : {"--frame N", "--frames A-B", "--spp N", "--width W", "--height H",
                          "--out PATH", "--seed S", "--threads N", "--max-depth D", "--eye X,Y,Z",
                          "--look-at X,Y,Z", "--up X,Y,Z", "--fov DEG", "--quiet", "--mode M"})
    EXPECT_NE(r.out.find(std::string("  ") + opt), std::string::npos) << opt;

  r = run_selective({"info", "--help"}, dir.path());
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("usage: selective info SCENE"), std::string::npos) << r.out;

  // --version agrees with project(... VERSION x.y) in CMakeLists.txt.
  const std::string cmake = slurp(fs::path(SELECTIVE_SOURCE_DIR) / "CMakeLists.txt");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(cmake, m, std::regex(R"(project\(selective VERSION ([0-9.]+))")));
  r = run_selective({"--version"}, dir.path());
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("selective " + m[1].str() + " ", 0), 0u) << r.out;
}

// ---- malformed scenes -------------------------------------------------------------------------

// Every broken scene and OBJ in tests/data: exit code 2 and one message that starts with the
// file and the line ("file:line:"), never a crash.
TEST(Cli, MalformedScenesReportTheirPath) {
  const fs::path folder = fs::path(SELECTIVE_TEST_DATA) / "malformed";
  std::vector<fs::path> files;
  if (fs::is_directory(folder))
    for (const auto& e : fs::directory_iterator(folder))
      if (e.is_regular_file() && e.path().filename().string()[0] != '.') files.push_back(e.path());
  ASSERT_GE(files.size(), 40u) << folder;
  // The OBJ corpus, except the two files that load (the cube, and one with a dropped face).
  for (const auto& e : fs::directory_iterator(fs::path(SELECTIVE_TEST_DATA) / "obj"))
    if (e.path().extension() == ".obj" && e.path().filename() != "cube.obj" &&
        e.path().filename() != "degenerate.obj")
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  TempDir dir("malformed");
  // A few at a time: most of each run is the program's start-up (dynamic loading), which
  // overlaps well even on two cores.
  constexpr size_t kParallel = 4;
  for (size_t begin = 0; begin < files.size(); begin += kParallel) {
    const size_t end = std::min(files.size(), begin + kParallel);
    std::vector<Spawned> running;
    for (size_t i = begin; i < end; ++i)
      running.push_back(spawn_selective({"info", files[i].string()}, dir.path()));
    for (size_t i = begin; i < end; ++i) {
      const fs::path& f = files[i];
      const RunResult r = finish(running[i - begin]);
      EXPECT_EQ(r.exit_code, 2) << f << "\n" << r.err;
      // "selective info: FILE:LINE:COL: ..." (the command, then where).
      const std::string where = "selective info: " + f.string() + ":";
      const std::string line = r.first_err_line();
      EXPECT_EQ(line.rfind(where, 0), 0u) << f << "\n" << r.err;
      // A line number follows, except for the whole-file problems of a scene.
      const bool numbered = line.size() > where.size() &&
                            std::isdigit(static_cast<unsigned char>(line[where.size()]));
      EXPECT_TRUE(numbered) << line;
      EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << r.err;
    }
  }
}

TEST(Cli, MalformedGltfSamplesExitTwoNamingTheFile) {
  SELECTIVE_NEED_GLTF_SAMPLES();
  TempDir dir("gltf-malformed");
  const auto& files = sel::test::kMalformedGltf;
  constexpr size_t kParallel = 4;
  const size_t n = std::size(files);
  for (size_t begin = 0; begin < n; begin += kParallel) {
    const size_t end = std::min(n, begin + kParallel);
    std::vector<Spawned> running;
    for (size_t i = begin; i < end; ++i)
      running.push_back(
          spawn_selective({"info", (sel::test::kGltfSamples / files[i]).string()}, dir.path()));
    for (size_t i = begin; i < end; ++i) {
      const std::string f = (sel::test::kGltfSamples / files[i]).string();
      const RunResult r = finish(running[i - begin]);
      EXPECT_EQ(r.exit_code, 2) << f << "\n" << r.err;
      EXPECT_EQ(r.first_err_line().rfind("selective info: " + f + ":", 0), 0u) << r.err;
      EXPECT_EQ(r.err_lines(), 1u) << r.err;
    }
  }
}

// A copy of BoxTextured whose texture is gone, or is not an image: exit code 2 with one line that
// names the file and the image, from render as from info (and no output file is started).
TEST(Cli, GltfWithAMissingOrBrokenTextureExitsTwoNamingTheImage) {
  SELECTIVE_NEED_GLTF_SAMPLES();
  TempDir dir("gltf-texture");
  const fs::path separate = sel::test::kGltfSamples / sel::test::kBoxTexturedForms[0];
  for (const char* f : {"BoxTextured.gltf", "BoxTextured0.bin"})
    fs::copy_file(separate.parent_path() / f, dir / f);
  const std::string gltf = (dir / "BoxTextured.gltf").string();
  for (const bool present : {false, true}) {
    if (present) std::ofstream(dir / "CesiumLogoFlat.png") << "not a picture";
    for (const char* command : {"info", "render"}) {
      std::vector<std::string> args = {command, gltf};
      if (std::string(command) == "render")
        args.insert(args.end(), {"--width", "8", "--height", "8", "--out", "out.exr"});
      const RunResult r = run_selective(args, dir.path());
      EXPECT_EQ(r.exit_code, 2) << r.err;
      EXPECT_EQ(r.err_lines(), 1u) << r.err;
      EXPECT_EQ(r.first_err_line().rfind("selective " + std::string(command) + ": " + gltf +
                                             ": image 0 \"CesiumLogoFlat.png\": ",
                                         0),
                0u)
          << r.err;
      EXPECT_NE(r.err.find(present ? "not a PNG or JPEG image" : "missing or unreadable"),
                std::string::npos)
          << r.err;
      EXPECT_FALSE(fs::exists(dir / "out.exr"));
    }
  }
}

TEST(Cli, GltfCameraOption) {
  SELECTIVE_NEED_GLTF_SAMPLES();
  TempDir dir("gltf-camera");
  const std::string cameras = (sel::test::kGltfSamples / "cameras/Cameras.gltf").string();
  RunResult r = run_selective({"info", cameras, "--camera", "camera0"}, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = run_selective({"info", cameras, "--camera", "camera1"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("\"camera1\" is orthographic, which is not supported"), std::string::npos)
      << r.err;
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  r = run_selective({"info", scene.string(), "--camera", "camera0"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("chooses among a glTF file's cameras"), std::string::npos) << r.err;
}

// ---- rendering ----------------------------------------------------------------------------------

// An emissive triangle that an animation grows from scale 0 (hidden) to 1: every frame
// renders. Frame 0's zero scale once stopped Embree on an invalid ray.
TEST(Cli, GltfAnimationFromZeroScaleRenders) {
  TempDir dir("gltf-anim");
  // One buffer as a data URI: 3 positions (0,0,0) (1,0,0) (0,1,0), key times 0 and 1, scales
  // (0,0,0) and (1,1,1), all float32.
  std::ofstream(dir / "grow.gltf") << R"({"asset": {"version": "2.0"}, "scene": 0,
    "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0.3, 0.3, 3]}],
    "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
    "materials": [{"emissiveFactor": [1, 1, 1], "doubleSided": true}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
    "buffers": [{"byteLength": 68, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AACAPwAAgD8="}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 36, "byteLength": 8},
                    {"buffer": 0, "byteOffset": 44, "byteLength": 24}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                   "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5126, "count": 2, "type": "SCALAR"},
                  {"bufferView": 2, "componentType": 5126, "count": 2, "type": "VEC3"}],
    "animations": [{"channels": [{"sampler": 0, "target": {"node": 0, "path": "scale"}}],
                    "samplers": [{"input": 1, "output": 2}]}]})";
  const RunResult r = run_selective({"render", "grow.gltf", "--width", "8", "--height", "8",
                                     "--frames", "0-24", "--out", "seq/", "--quiet"},
                                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const sel::ImageRGB first = sel::read_rgb((dir / "seq/grow.0000.exr").string());
  const sel::ImageRGB last = sel::read_rgb((dir / "seq/grow.0024.exr").string());
  double sum_first = 0, sum_last = 0;
  for (size_t i = 0; i < first.size(); ++i) {
    sum_first += double(sel::luminance(first.pixels[i]));
    sum_last += double(sel::luminance(last.pixels[i]));
  }
  EXPECT_EQ(sum_first, 0.0) << "hidden at frame 0";
  EXPECT_GT(sum_last, 1.0) << "the grown triangle glows at frame 24";
}

// The same box as .gltf with a .bin, as .glb and with data URIs: the same pixels. Debian's copy
// of the separate form samples its texture with MIRRORED_REPEAT and CLAMP_TO_EDGE where the
// Khronos original (and the other two forms) repeat, and its uvs run to 6: it is rendered as it
// is (and must differ: the wrap modes are honoured), and as a copy whose sampler says REPEAT,
// which must give the others' pixels exactly.
TEST(Cli, GltfBoxTexturedRendersTheSameImageInEveryForm) {
  SELECTIVE_NEED_GLTF_SAMPLES();
  TempDir dir("gltf-box");
  const fs::path separate = sel::test::kGltfSamples / sel::test::kBoxTexturedForms[0];
  for (const char* f : {"BoxTextured.gltf", "BoxTextured0.bin", "CesiumLogoFlat.png"})
    fs::copy_file(separate.parent_path() / f, dir / f);
  std::string json;
  {
    std::ifstream in(dir / "BoxTextured.gltf");
    json.assign(std::istreambuf_iterator<char>(in), {});
  }
  for (const char* mode : {"\"wrapS\": 33648", "\"wrapT\": 33071"}) {
    const size_t at = json.find(mode);
    ASSERT_NE(at, std::string::npos) << mode;
    json.replace(at + 9, 5, "10497");  // after `"wrapS": `
  }
  std::ofstream(dir / "BoxTextured.gltf", std::ios::trunc) << json;

  std::vector<std::string> files;
  for (const char* f : sel::test::kBoxTexturedForms)
    files.push_back((sel::test::kGltfSamples / f).string());
  files.push_back((dir / "BoxTextured.gltf").string());
  std::vector<sel::ImageRGB> images;
  int form = 0;
  for (const std::string& f : files) {
    const std::string out = (dir / ("box" + std::to_string(form++) + ".exr")).string();
    // Seen from a corner, so that three faces and the sky behind show.
    const RunResult r = run_selective({"render", f, "--spp", "2", "--width", "32", "--height", "32",
                                       "--eye", "1.5,1.2,2", "--look-at", "0,0,0", "--out", out,
                                       "--quiet"},
                                      dir.path());
    ASSERT_EQ(r.exit_code, 0) << f << "\n" << r.err;
    images.push_back(sel::read_rgb(out));
  }
  double lo = 1e9, hi = 0;
  for (const sel::vec3& c : images[1].pixels) {
    lo = std::min(lo, double(sel::luminance(c)));
    hi = std::max(hi, double(sel::luminance(c)));
  }
  EXPECT_LT(lo, 0.9 * hi) << "the box must stand out from the sky";
  const auto same = [&](size_t a, size_t b) {
    for (size_t p = 0; p < images[a].size(); ++p)
      if (images[a].pixels[p] != images[b].pixels[p]) return false;
    return images[a].size() == images[b].size();
  };
  EXPECT_TRUE(same(1, 2)) << ".glb and data URIs";
  EXPECT_TRUE(same(1, 3)) << ".gltf + .bin + .png with the original's sampler";
  EXPECT_FALSE(same(0, 1)) << "mirrored and clamped wrapping must show";
}

// The bundled glTF scene through the commands: info lists what the file brings, its animated
// camera moves between the first and last frames, and --camera picks the still one.
TEST(Cli, BundledGltfSceneRendersWithItsLightsTexturesAndCameras) {
  TempDir dir("courtyard");
  const std::string scene = std::string(SELECTIVE_SOURCE_DIR) + "/scenes/courtyard.glb";
  RunResult r = run_selective({"info", scene}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* part :
       {"3 punctual", "sun   directional", "bulb  point", "spot  spot", "textures    5",
        "cameras     2 (in use: dolly;", "frames      49 at 24 fps", "1 animated"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << "\n" << r.out;
  EXPECT_EQ(r.err.find("studio look"), std::string::npos) << r.err;
  r = run_selective({"snapshot", scene, "--frame", "24", "--width", "32", "--height", "32",
                     "--out", "snap", "--quiet"},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = slurp(dir / "snap/courtyard.0024.visibility.json");
  EXPECT_NE(json.find("\"sun_maps\": 1"), std::string::npos) << json;  // the sun's shadow
  EXPECT_NE(json.find("\"lights_used\": 4"), std::string::npos) << json;  // 3 + the sign
  for (const char* frame : {"0-0", "48-48"}) {
    r = run_selective({"render", scene, "--width", "24", "--height", "24", "--spp", "2",
                       "--frames", frame, "--out", "seq/", "--quiet"},
                      dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const sel::ImageRGB first = sel::read_rgb((dir / "seq/courtyard.0000.exr").string());
  const sel::ImageRGB last = sel::read_rgb((dir / "seq/courtyard.0048.exr").string());
  double sum = 0, diff = 0;
  for (size_t i = 0; i < first.size(); ++i) {
    sum += double(sel::luminance(first.pixels[i]));
    diff += std::abs(double(sel::luminance(first.pixels[i] - last.pixels[i])));
  }
  EXPECT_GT(sum / double(first.size()), 0.02) << "lit by its own lights";
  EXPECT_GT(diff, 0.1 * sum) << "the dolly moves the view";
  r = run_selective({"render", scene, "--camera", "overview", "--spp", "1", "--frames", "0-0",
                     "--out", "over/", "--quiet"},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The overview camera's aspect ratio (1.5) sets the image shape: 768 x 512.
  const sel::ImageRGB over = sel::read_rgb((dir / "over/courtyard.0000.exr").string());
  EXPECT_EQ(over.width, 768);
  EXPECT_EQ(over.height, 512);
}

TEST(Cli, InfoDescribesTheScene) {
  TempDir dir("info");
  const fs::path scene = write_scene(dir, "tiny.json", 3);
  const RunResult r = run_selective({"info", scene.string()}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("triangles   4\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("objects     2 (1 animated)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("lamp"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames      3 at 24 fps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("resolution  16x16, 2 spp, max depth 2"), std::string::npos) << r.out;
  // Lamp: 0.4 x 0.4, radiance 10 (luminance 10), one-sided: 0.16 * pi * 10 = 5.02655.
  EXPECT_NE(r.out.find("2 emissive triangles, emitted power 5.02655 "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("grey"), std::string::npos);
  EXPECT_NE(r.out.find("plastic"), std::string::npos);
  EXPECT_NE(r.out.find("bounds      (-1, 0, -1) to (1, 1, 1)"), std::string::npos) << r.out;
}

TEST(Cli, RenderWritesImagesAndStats) {
  TempDir dir("render");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const fs::path out = dir / "renders";
  const RunResult r =
      run_selective({"render", scene.string(), "--mode", "uniform", "--out",
                     (out / "shot.exr").string(), "--quiet", "--seed", "7", "--no-denoise"},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // --quiet: no summary
  // Exactly the four files: no temporaries, no probe (and, raw, no .noisy.exr).
  EXPECT_EQ(entries(out),
            (std::vector<std::string>{"shot.exr", "shot.png", "shot.spp.png", "shot.stats.json"}));

  const sel::ImageRGB exr = sel::read_rgb((out / "shot.exr").string());
  ASSERT_EQ(exr.width, 16);
  ASSERT_EQ(exr.height, 16);
  double sum = 0;
  for (const sel::vec3& c : exr.pixels) {
    ASSERT_TRUE(sel::is_finite(c));
    sum += double(sel::luminance(c));
  }
  EXPECT_GT(sum, 0.0) << "the lit floor must show";

  // The PNG is the EXR, clamped and sRGB-encoded.
  const sel::ImageRGB png = sel::read_rgb((out / "shot.png").string());
  ASSERT_EQ(png.size(), exr.size());
  for (size_t i = 0; i < exr.size(); ++i)
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(sel::srgb_encode(png.pixels[i][c]),
                  sel::srgb_encode(std::clamp(exr.pixels[i][c], 0.f, 1.f)), 0.5f / 255.f + 1e-6f);

  // Uniform: every pixel has the maximum count, so the map is white.
  const sel::ImageF spp = sel::read_grey((out / "shot.spp.png").string());
  ASSERT_EQ(spp.size(), 256u);
  for (float v : spp.pixels) ASSERT_FLOAT_EQ(v, 1.f);

  const std::string json = slurp(out / "shot.stats.json");
  EXPECT_NE(json.find("\"scene\": \"tiny\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"exr\": \"shot.exr\""), std::string::npos) << json;
  EXPECT_EQ(json_value(json, "frame"), 0);
  EXPECT_EQ(json_value(json, "width"), 16);
  EXPECT_EQ(json_value(json, "height"), 16);
  EXPECT_EQ(json_value(json, "spp"), 2);
  EXPECT_EQ(json_value(json, "max_depth"), 2);
  EXPECT_EQ(json_value(json, "seed"), 7);
  EXPECT_GE(json_value(json, "threads"), 1);
  EXPECT_EQ(json_value(json, "samples"), 16 * 16 * 2);
  EXPECT_EQ(json_value(json, "camera_rays"), 16 * 16 * 2);
  const double rays = json_value(json, "rays");
  EXPECT_EQ(rays, json_value(json, "camera_rays") + json_value(json, "extension_rays") +
                      json_value(json, "shadow_rays"));
  EXPECT_GT(json_value(json, "shadow_rays"), 0) << "next-event estimation sees the lamp";
  const double trace_s = json_value(json, "trace_s");
  EXPECT_GT(trace_s, 0);
  EXPECT_NEAR(json_value(json, "rays_per_s"), rays / trace_s, 1e-6 * rays / trace_s);
  for (const char* t : {"load_s", "build_s", "set_frame_s", "write_s"}) {
    EXPECT_GE(json_value(json, t), 0) << t;
    EXPECT_LT(json_value(json, t), 60) << t;
  }
  EXPECT_GE(json_value(json, "total_s"), json_value(json, "load_s") + json_value(json, "build_s") +
                                             trace_s + json_value(json, "write_s") - 1e-3);
  EXPECT_EQ(json_value(json, "nonfinite_samples"), 0);
}

TEST(Cli, SnapshotWritesItsBuffers) {
  TempDir dir("snapshot");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const fs::path out = dir / "snaps";
  const RunResult r = run_selective(
      {"snapshot", scene.string(), "--out", out.string(), "--visibility", "queries"}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(entries(out),
            (std::vector<std::string>{"tiny.0000.depth.exr", "tiny.0000.depth.png",
                                      "tiny.0000.ids.exr", "tiny.0000.ids.png",
                                      "tiny.0000.motion.exr", "tiny.0000.motion.png",
                                      "tiny.0000.preview.exr", "tiny.0000.preview.png",
                                      "tiny.0000.visibility.json"}));
  // The preview is lit where the ids say something is, and finite everywhere.
  const sel::ImageRGB preview = sel::read_rgb((out / "tiny.0000.preview.exr").string());
  ASSERT_EQ(preview.width, 16);
  double lit = 0;
  for (const sel::vec3& c : preview.pixels) {
    ASSERT_TRUE(sel::is_finite(c));
    lit += sel::luminance(c) > 0.f;
  }
  EXPECT_GT(lit, 0);
  const sel::ImageF ids = sel::read_grey((out / "tiny.0000.ids.exr").string());
  ASSERT_EQ(ids.width, 16);
  ASSERT_EQ(ids.height, 16);
  double covered = 0;
  for (float v : ids.pixels) {
    ASSERT_EQ(v, std::floor(v));
    ASSERT_GE(v, 0.f);
    covered += v > 0.f;
  }
  EXPECT_GT(covered, 0);
  const std::string json = slurp(out / "tiny.0000.visibility.json");
  EXPECT_NE(json.find("\"visibility\": \"queries\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"motion_pass\": \"no\""), std::string::npos) << json;  // a still
  EXPECT_NE(json.find("\"sun_maps\": 0"), std::string::npos) << json;  // no directional light
  double counted = 0;
  for (size_t at = json.find("\"pixels."); at != std::string::npos;
       at = json.find("\"pixels.", at + 1))
    counted += std::stod(json.substr(json.find(':', at) + 1));
  EXPECT_EQ(counted, covered) << json;
}

// ---- saliency ------------------------------------------------------------------------------

TEST(Cli, SaliencyOfAStillSkipsMotionAndHabituation) {
  TempDir dir("saliency-still");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const fs::path out = dir / "maps";
  const RunResult r = run_selective(
      {"saliency", scene.string(), "--out", out.string(), "--width", "64", "--height", "64",
       "--colormap"},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> expected;
  // The attention model's channels: its spectral residual and centre prior too.
  for (const char* name :
       {"by", "centre", "depth", "edges", "luminance", "rg", "saliency", "spectral"})
    for (const char* ext : {".colour.png", ".exr", ".png"})
      expected.push_back(std::string("tiny.0000.") + name + ext);
  expected.push_back("tiny.0000.saliency.json");
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(entries(out), expected);
  const std::string json = slurp(out / "tiny.0000.saliency.json");
  EXPECT_NE(json.find("\"channel.motion\": \"still frame\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"channel.habituation\": \"still frame\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"channel.depth\": \"computed\""), std::string::npos) << json;
  const sel::ImageF map = sel::read_grey((out / "tiny.0000.saliency.exr").string());
  ASSERT_EQ(map.width, 64);
  float hi = 0;
  for (float v : map.pixels) {
    ASSERT_TRUE(std::isfinite(v));
    ASSERT_GE(v, 0.f);
    ASSERT_LE(v, 1.f);
    hi = std::max(hi, v);
  }
  EXPECT_GT(hi, 0.1f);
}

// Habituation at frame N from the frames before it: the same whether frames 0..N are computed
// in order or N alone (which draws 0..N-1 for visibility only), and equal to the formula for
// N frames on screen.
TEST(Cli, SaliencyHabituationIsTheSameInOrderOrAlone) {
  TempDir dir("saliency-habituation");
  const fs::path scene = write_scene(dir, "tiny.json", 6);
  // The classic model: its habituation channel is 0 on the background (the attention model's
  // is 1 there, a factor), which the count below relies on.
  const std::vector<std::string> common = {"--model", "classic", "--width", "48", "--height",
                                           "48", "--channels",
                                           "habituation,depth", "--habituation-h", "0.1",
                                           "--habituation-a", "1", "--quiet"};
  std::vector<std::string> in_order = {"saliency", scene.string(), "--frames", "0-4", "--out",
                                       (dir / "a").string()};
  std::vector<std::string> alone = {"saliency", scene.string(), "--frame", "4", "--out",
                                    (dir / "b").string()};
  in_order.insert(in_order.end(), common.begin(), common.end());
  alone.insert(alone.end(), common.begin(), common.end());
  RunResult r = run_selective(in_order, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_selective(alone, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"habituation", "saliency"}) {
    const std::string file = std::string("tiny.0004.") + name + ".exr";
    const sel::ImageF a = sel::read_grey((dir / "a" / file).string());
    const sel::ImageF b = sel::read_grey((dir / "b" / file).string());
    ASSERT_EQ(a.pixels.size(), 48u * 48u);
    EXPECT_EQ(a.pixels, b.pixels) << name;
  }
  // Both objects are on screen in every frame: t = 4 frames / 24 fps before frame 4.
  const double t = 4.0 / 24.0, expected = std::exp(-(t * t) / (2 * 0.1 * 0.1));
  const sel::ImageF h = sel::read_grey((dir / "a" / "tiny.0004.habituation.exr").string());
  size_t on_objects = 0;
  for (float v : h.pixels) {
    if (v == 0.f) continue;  // background
    EXPECT_NEAR(v, expected, 1e-5);
    ++on_objects;
  }
  EXPECT_GT(on_objects, 100u);
  // Frame 0: nothing has been on screen yet.
  const sel::ImageF first = sel::read_grey((dir / "a" / "tiny.0000.habituation.exr").string());
  for (float v : first.pixels) ASSERT_TRUE(v == 0.f || v == 1.f);
}

TEST(Cli, SaliencyOfAPictureRunsTheImageChannels) {
  TempDir dir("saliency-image");
  sel::ImageRGB picture(40, 40, sel::vec3(0.2f));
  for (int y = 15; y < 25; ++y)
    for (int x = 15; x < 25; ++x) picture.at(x, y) = sel::vec3(0.9f, 0.1f, 0.1f);
  sel::write_png((dir / "square.png").string(), picture);
  const fs::path out = dir / "maps";
  RunResult r = run_selective({"saliency", "--image", (dir / "square.png").string(), "--out",
                               out.string(), "--quiet"},
                              dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(entries(out),
            (std::vector<std::string>{"square.by.exr", "square.by.png", "square.centre.exr",
                                      "square.centre.png", "square.edges.exr",
                                      "square.edges.png", "square.luminance.exr",
                                      "square.luminance.png", "square.rg.exr", "square.rg.png",
                                      "square.saliency.exr", "square.saliency.json",
                                      "square.saliency.png", "square.spectral.exr",
                                      "square.spectral.png"}));
  const std::string json = slurp(out / "square.saliency.json");
  EXPECT_NE(json.find("\"channel.depth\": \"no input\""), std::string::npos) << json;
  // 40 pixels: levels 0..5, so only the pair (2, 5).
  EXPECT_EQ(json_value(json, "pairs_used"), 1) << json;
  // The map peaks on the red square.
  const sel::ImageF map = sel::read_grey((out / "square.saliency.exr").string());
  size_t best = 0;
  for (size_t i = 0; i < map.pixels.size(); ++i)
    if (map.pixels[i] > map.pixels[best]) best = i;
  EXPECT_GE(int(best % 40), 13);
  EXPECT_LE(int(best % 40), 26);
  EXPECT_GE(int(best / 40), 13);
  EXPECT_LE(int(best / 40), 26);

  r = run_selective({"saliency", "--image", (dir / "missing.png").string(), "--out",
                     out.string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;  // bad input, as a missing scene is
  EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
}

// compare: the metrics of a constant offset, known without the library; a picture against
// itself; a size mismatch and a map of the wrong size named in one line, exit 2; a missing file
// named, exit 1.
TEST(Cli, CompareReportsEveryMetric) {
  TempDir dir("compare");
  const fs::path a = dir / "a.exr", b = dir / "b.exr", small = dir / "small.exr";
  sel::ImageRGB ref(32, 24, sel::vec3(0.2f, 0.5f, 0.0f)), img(32, 24, sel::vec3(0.3f, 0.6f, 0.1f));
  for (int x = 0; x < 32; ++x) ref.at(x, 12) = img.at(x, 12) = sel::vec3(0.8f);  // some structure
  sel::write_exr(a.string(), img);
  sel::write_exr(b.string(), ref);
  sel::write_exr(small.string(), sel::ImageRGB(16, 16, sel::vec3(0.5f)));
  const fs::path json = dir / "m.json";
  RunResult r = run_selective({"compare", a.string(), b.string(), "--json", json.string()},
                              dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"rmse", "relmse", "psnr", "ssim", "weighted", "luminance"})
    EXPECT_NE(r.out.find(name), std::string::npos) << r.out;
  const std::string j = slurp(json);
  // 23 of 24 rows off by 0.1 in every channel, one row exact.
  EXPECT_NEAR(json_value(j, "rmse"), 0.1 * std::sqrt(23.0 / 24.0), 1e-6) << j;
  const double rel = (0.01 / 0.05 + 0.01 / 0.26 + 0.01 / 0.01) / 3.0 * 23.0 / 24.0;
  EXPECT_NEAR(json_value(j, "relmse"), rel, 1e-6) << j;
  EXPECT_LT(json_value(j, "ssim"), 1.0);
  EXPECT_GT(json_value(j, "weighted_rmse"), 0.0);

  // The JSON of the first run is not replaced without --force.
  r = run_selective({"compare", b.string(), b.string(), "--json", json.string()}, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("m.json\" exists; --force overwrites"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(json), j);
  r = run_selective({"compare", b.string(), b.string(), "--json", json.string(), "--force"},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string same = slurp(json);
  EXPECT_EQ(json_value(same, "rmse"), 0.0);
  EXPECT_NEAR(json_value(same, "ssim"), 1.0, 1e-12);
  EXPECT_NE(same.find("\"psnr_db\": null"), std::string::npos) << same;  // +inf

  r = run_selective({"compare", a.string(), small.string()}, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("is 32x24 but"), std::string::npos) << r.err;
  r = run_selective({"compare", a.string(), b.string(), "--map", small.string()}, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--map: "), std::string::npos) << r.err;
  r = run_selective({"compare", (dir / "missing.exr").string(), b.string()}, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("missing.exr"), std::string::npos) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
}

// bench at a tiny size: every strategy's row, the plots and the table; the reference cached
// and reused (the second run renders no reference), and made again with --fresh-reference.
TEST(Cli, BenchComparesEveryStrategyAndCachesTheReference) {
  TempDir dir("bench");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const fs::path out = dir / "bench";
  std::vector<std::string> args = {"bench", scene.string(), "--out", out.string(),
                                         "--width", "24", "--height", "20", "--reference-spp",
                                         "32"};
  RunResult r = run_selective(args, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("reference at 32 spp"), std::string::npos) << r.err;
  std::ifstream csv(out / "bench.csv");
  std::string line;
  std::vector<std::string> strategies;
  std::map<std::string, double> rmse, weighted, salient, vs_uniform, denoise_s;
  std::map<std::string, std::string> budget;  // budget_spp as the CSV writes it, e.g. "4"
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("scene,strategy,family,", 0), 0u) << line;
  EXPECT_NE(line.find(",weighted_rmse,salient_rmse,weighted_rmse_vs_uniform"), std::string::npos)
      << line;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.push_back("");  // getline drops an empty last cell
    ASSERT_EQ(cells.size(), 19u) << line;
    strategies.push_back(cells[1]);
    rmse[cells[1]] = std::stod(cells[12]);
    budget[cells[1]] = cells[3];
    weighted[cells[1]] = std::stod(cells[16]);
    salient[cells[1]] = std::stod(cells[17]);
    denoise_s[cells[1]] = std::stod(cells[10]);
    if (!cells[18].empty()) vs_uniform[cells[1]] = std::stod(cells[18]);
  }
  EXPECT_EQ(strategies, (std::vector<std::string>{
                            "uniform 1",   "uniform 1 +dn",   "uniform 2",   "uniform 2 +dn",
                            "uniform 4",   "uniform 4 +dn",   "uniform 8",   "uniform 8 +dn",
                            "uniform 16",  "uniform 16 +dn",  "uniform 64",  "uniform 256",
                            "selective",   "selective +dn",   "selective@2", "selective@2 +dn",
                            "selective@4", "selective@4 +dn", "selective@8", "selective@8 +dn",
                            "adaptive@4",  "adaptive@4 +dn",  "hybrid@4",    "hybrid@4 +dn",
                            "adaptive@8",  "adaptive@8 +dn",  "hybrid@8",    "hybrid@8 +dn"}));
  EXPECT_LT(rmse["uniform 16"], rmse["uniform 1"]);
  EXPECT_LT(rmse["uniform 256"], rmse["uniform 16"]);
  // Every denoised row is timed with its denoiser.
  for (const std::string& strategy : strategies)
    EXPECT_EQ(denoise_s[strategy] > 0.0, strategy.ends_with(" +dn")) << strategy;
  // The error over the reference map's most salient quarter, on every row; the weighted error
  // over uniform's at equal mean spp on the rows with a budget, and only there.
  for (const std::string& strategy : strategies) {
    EXPECT_TRUE(std::isfinite(salient[strategy])) << strategy;
    EXPECT_GE(salient[strategy], 0.0) << strategy;
  }
  EXPECT_GT(salient["uniform 1"], salient["uniform 16"]);
  for (const char* strategy :
       {"selective@2", "selective@4", "selective@8", "adaptive@4", "hybrid@4", "adaptive@8",
        "hybrid@8", "hybrid@4 +dn", "selective@8 +dn"}) {
    ASSERT_EQ(vs_uniform.count(strategy), 1u) << strategy;
    // Over uniform at the budget's spp, raw over raw and denoised over denoised: recomputed
    // from the rows' own weighted RMSE, so that a ratio taken the wrong way up or against
    // another row fails. Whether selective is below 1 is a claim about real scenes at a real
    // size, which this 24x20 floor cannot carry: app_headline_test's EqualWork gates it.
    const std::string uniform = "uniform " + budget[strategy] +
                                (std::string_view(strategy).ends_with(" +dn") ? " +dn" : "");
    ASSERT_GT(weighted[uniform], 0.0) << uniform;
    EXPECT_NEAR(vs_uniform[strategy], weighted[strategy] / weighted[uniform],
                1e-4 * vs_uniform[strategy])
        << strategy << " against " << uniform;
  }
  for (const char* strategy : {"uniform 4", "uniform 16", "selective", "uniform 4 +dn"})
    EXPECT_EQ(vs_uniform.count(strategy), 0u) << strategy;
  for (const char* m : {"weighted_rmse", "salient_rmse", "rmse", "relmse", "psnr", "dssim"})
    EXPECT_TRUE(fs::is_regular_file(out / ("tiny." + std::string(m) + ".svg"))) << m;
  const std::string md = slurp(out / "bench.md");
  EXPECT_NE(md.find("| tiny | hybrid@8 |"), std::string::npos) << md;
  EXPECT_NE(md.find("selective / uniform time at equal weighted error"), std::string::npos);
  // The attainable bound closes the tiny scene's summary row: two fractions in (0, 1].
  const size_t row = md.find("| tiny | ", md.find("fewest samples for uniform 16's weighted error"));
  ASSERT_NE(row, std::string::npos) << md;
  std::vector<std::string> cells;
  std::stringstream ss(md.substr(row, md.find('\n', row) - row));
  for (std::string c; std::getline(ss, c, '|');) cells.push_back(c);
  ASSERT_EQ(cells.size(), 7u) << md;  // "", the scene, 5 columns
  for (size_t k : {5u, 6u}) {
    const double fraction = std::stod(cells[k]);
    EXPECT_GT(fraction, 0.0) << cells[k];
    EXPECT_LE(fraction, 1.0) << cells[k];
  }
  // Equal work: selective@M and hybrid@M over uniform M, then the paper's mapping's mean spp,
  // its time over uniform 16's and both one's error on the salient quarter, every cell a
  // finite number.
  const size_t work = md.find("| tiny | ", md.find("selective@4 / uniform 4"));
  ASSERT_NE(work, std::string::npos) << md;
  cells.clear();
  std::stringstream ws(md.substr(work, md.find('\n', work) - work));
  for (std::string c; std::getline(ws, c, '|');) cells.push_back(c);
  ASSERT_EQ(cells.size(), 11u) << md;  // "", the scene, 9 columns
  for (size_t k = 2; k < 11; ++k) {
    const double v = std::stod(cells[k]);
    EXPECT_TRUE(std::isfinite(v)) << cells[k];
    EXPECT_GT(v, 0.0) << cells[k];
  }
  EXPECT_NEAR(std::stod(cells[4]), vs_uniform["selective@8"], 1e-3);
  EXPECT_NEAR(std::stod(cells[6]), vs_uniform["hybrid@8"], 1e-3);
  EXPECT_NEAR(std::stod(cells[10]), salient["uniform 16"], 1e-5);
  const std::vector<std::string> refs = entries(out / "references");
  ASSERT_EQ(refs.size(), 1u);
  const auto written = fs::last_write_time(out / "references" / refs[0]);

  // A second run needs --force for its tables; the cached reference is reused.
  r = run_selective(args, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bench.csv\" exists"), std::string::npos) << r.err;
  args.push_back("--force");
  r = run_selective(args, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("reference from"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("reference at"), std::string::npos) << r.err;
  EXPECT_EQ(fs::last_write_time(out / "references" / refs[0]), written);

  std::vector<std::string> fresh = args;
  fresh.push_back("--fresh-reference");
  r = run_selective(fresh, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("reference at 32 spp"), std::string::npos) << r.err;
  // Another size is another key.
  std::vector<std::string> other = args;
  other[5] = "26";
  ASSERT_EQ(run_selective(other, dir.path()).exit_code, 0);
  EXPECT_EQ(entries(out / "references").size(), 2u);
}

// pairs: a still and an animated scene; the files, the display size, the manifest's fields and
// the experiment page with the manifest inlined; the order within a pair follows the seed.
TEST(Cli, PairsWritesStimuliManifestAndPage) {
  TempDir dir("pairs");
  const fs::path still = write_scene(dir, "still.json", 1);
  const fs::path moving = write_scene(dir, "moving.json", 3);
  const fs::path out = dir / "pairs";
  RunResult r = run_selective({"pairs", still.string(), moving.string(), "--out", out.string(),
                               "--width", "30", "--height", "24", "--frames", "0-1", "--quiet"},
                              dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"still-0/1.png", "still-0/2.png", "moving-0-1/1/0000.png",
                        "moving-0-1/1/0001.png", "moving-0-1/2/0000.png", "moving-0-1/2/0001.png",
                        "manifest.json", "manifest.csv", "experiment.html"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  const sel::ImageRGB shown = sel::read_rgb((out / "still-0/1.png").string());
  EXPECT_EQ(shown.width, 20);  // 2/3 of the render
  EXPECT_EQ(shown.height, 16);
  const std::string m = slurp(out / "manifest.json");
  EXPECT_NE(m.find("\"kind\": \"animation\""), std::string::npos) << m;
  EXPECT_NE(m.find("\"frames\": [0, 1]"), std::string::npos) << m;
  EXPECT_GT(json_value(m, "ssim"), 0.0) << m;
  EXPECT_GT(json_value(m, "selective_mean_spp"), 0.0) << m;
  const std::string page = slurp(out / "experiment.html");
  EXPECT_EQ(page.find("MANIFEST_JSON"), std::string::npos);
  EXPECT_NE(page.find("\"id\": \"moving-0-1\""), std::string::npos);
  // The reference's position over a few seeds: both occur.
  std::set<int> positions;
  for (int seed = 1; seed <= 8; ++seed) {
    r = run_selective({"pairs", still.string(), "--out", (dir / "s").string(), "--width", "16",
                       "--height", "16", "--seed", std::to_string(seed), "--quiet", "--force"},
                      dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    positions.insert(int(json_value(slurp(dir / "s" / "manifest.json"), "reference")));
  }
  EXPECT_EQ(positions, (std::set<int>{1, 2}));

  // Any two renders: a denoised default render at 4 mean spp against uniform 64.
  r = run_selective(
      {"pairs", still.string(), "--out", (dir / "dn").string(), "--width", "30", "--height", "24",
       "--reference", "uniform:64", "--test", "adaptive:4+dn", "--quiet"},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string dm = slurp(dir / "dn" / "manifest.json");
  EXPECT_EQ(json_value(dm, "reference_spp"), 64) << dm;
  EXPECT_NE(dm.find("\"test_render\": \"adaptive:4+dn\""), std::string::npos) << dm;
  EXPECT_NEAR(json_value(dm, "selective_mean_spp"), 4.0, 1e-3) << dm;
  EXPECT_GT(json_value(dm, "ssim"), 0.9) << dm;
}

// analyze: the answers of two files against a manifest, the table on stdout and the three
// files; a malformed answer file named with its line, exit 2.
TEST(Cli, AnalyzeTalliesAnswersAgainstTheManifest) {
  TempDir dir("analyze");
  std::ofstream(dir / "manifest.json")
      << R"({ "pairs": [ { "id": "a-0", "scene": "a", "kind": "still", "reference": 1 },
                         { "id": "b-0", "scene": "b", "kind": "still", "reference": 2 } ] })";
  std::ofstream(dir / "one.csv") << "participant,pair,picked\nann,a-0,1\nann,b-0,2\n";
  std::ofstream(dir / "two.csv") << "participant,pair,picked\nbob,a-0,2\nbob,b-0,2\n";
  RunResult r = run_selective({"analyze", (dir / "one.csv").string(), (dir / "two.csv").string(),
                               "--manifest", (dir / "manifest.json").string()},
                              dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("4 answers from 2 participants"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| a-0 | a | 2 | 1 | 0.50 | 1 | too few answers to test at alpha = 0.05 "
                       "(6 needed) |"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("| b | 2 | 2 | 1.00 | 0.5 |"), std::string::npos) << r.out;
  for (const char* f : {"analysis.md", "analysis.csv", "analysis.svg"})
    EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  std::ofstream(dir / "bad.csv") << "participant,pair,picked\nann,a-0,left\n";
  r = run_selective({"analyze", (dir / "bad.csv").string(), "--manifest",
                     (dir / "manifest.json").string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.csv:2: picked must be 1 or 2"), std::string::npos) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
}

// ---- selective rendering ----------------------------------------------------------------------

// The counts of a .spp.png whose white is `white` samples (its stats.json's spp_png_white).
std::vector<uint64_t> spp_counts(const fs::path& spp_png, int white) {
  const sel::ImageF m = sel::read_grey(spp_png.string());
  std::vector<uint64_t> n;
  for (float v : m.pixels) n.push_back(uint64_t(std::lround(v * float(white))));
  return n;
}

TEST(Cli, RenderSelectiveSharesSamplesByTheMap) {
  TempDir dir("selective");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  RunResult r =
      run_selective({"render", scene.string(), "--width", "48", "--height", "40", "--allocation",
                     "paper", "--no-denoise", "--out", (dir / "a" / "shot.exr").string()},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.rfind("selective render: tiny, 1 frame of 48x40, selective 1-16 spp", 0), 0u)
      << r.err;
  EXPECT_EQ(entries(dir / "a"),
            (std::vector<std::string>{"shot.exr", "shot.png", "shot.spp.png", "shot.stats.json"}));
  std::string json = slurp(dir / "a" / "shot.stats.json");
  EXPECT_NE(json.find("\"mode\": \"selective\""), std::string::npos) << json;
  EXPECT_NE(json.find("motion (still frame)"), std::string::npos) << json;
  EXPECT_NE(json.find("\"motion_pass\": \"no\""), std::string::npos) << json;
  // A selective frame's stats name its cap max_spp, and no "spp" that could pass for its count.
  EXPECT_EQ(json_value(json, "max_spp"), 16);
  EXPECT_EQ(json.find("\"spp\":"), std::string::npos) << json;
  // The sample map's white is the frame's most samples, so its brightest pixel is white.
  const int white = int(json_value(json, "spp_png_white"));
  const std::vector<uint64_t> n = spp_counts(dir / "a" / "shot.spp.png", white);
  uint64_t sum = 0, lo = 255, hi = 0;
  for (uint64_t v : n) sum += v, lo = std::min(lo, v), hi = std::max(hi, v);
  EXPECT_EQ(hi, uint64_t(white));
  EXPECT_EQ(lo, 1u);
  // The composite is the weighted mean of the channels, so its peak (and the count there) is
  // below the maximum unless every channel peaks at one pixel.
  EXPECT_GT(hi, 4u);
  EXPECT_LE(hi, 16u);
  EXPECT_EQ(json_value(json, "samples"), double(sum));
  EXPECT_NEAR(json_value(json, "mean_spp"), double(sum) / (48 * 40), 1e-9);
  EXPECT_GT(json_value(json, "fixed_pixels"), 0) << "background above the floor";
  EXPECT_NEAR(json_value(json, "samples_saved"), 1.0 - double(sum) / (16.0 * 48 * 40), 1e-9);

  // A budget: the mean within 0.5 % (3 is within reach: the fixed pixels hold 1 each).
  r = run_selective(
      {"render", scene.string(), "--width", "48", "--height", "40", "--mean-spp", "3",
       "--allocation", "paper", "--quiet", "--out", (dir / "b" / "shot.exr").string()},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json = slurp(dir / "b" / "shot.stats.json");
  EXPECT_NEAR(json_value(json, "mean_spp"), 3.0, 0.015) << json;
  EXPECT_NE(json.find("\"adaptive\": false"), std::string::npos) << json;

  // --adaptive (the default): the default budget of 4 and cap of 16, its first pass recorded.
  r = run_selective({"render", scene.string(), "--width", "48", "--height", "40", "--adaptive",
                     "--quiet", "--out", (dir / "e" / "shot.exr").string()},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json = slurp(dir / "e" / "shot.stats.json");
  EXPECT_NE(json.find("\"adaptive\": true"), std::string::npos) << json;
  EXPECT_NEAR(json_value(json, "mean_spp"), 4.0, 1e-3) << json;
  EXPECT_EQ(json_value(json, "max_spp"), 16) << json;
  EXPECT_NEAR(json_value(json, "pilot_mean_spp"), 2.8, 0.01) << json;
  EXPECT_EQ(json_value(json, "samples"), 4 * 48 * 40) << json;
  EXPECT_NE(json.find("\"top_up_map\": \"first pass\""), std::string::npos) << json;
  EXPECT_GT(json_value(json, "noise_dispersion"), 0.0) << json;
  const double trust = json_value(json, "noise_local_trust");
  EXPECT_TRUE(trust >= 0.0 && trust <= 1.0) << json;

  // A map from elsewhere: all white gives every pixel but the fixed ones the maximum.
  sel::write_exr((dir / "white.exr").string(), sel::ImageF(48, 40, 1.f));
  r = run_selective({"render", scene.string(), "--width", "48", "--height", "40", "--map",
                     (dir / "white.exr").string(), "--max-spp", "4", "--allocation", "paper",
                     "--quiet", "--out", (dir / "c" / "shot.exr").string()},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json = slurp(dir / "c" / "shot.stats.json");
  const double fixed = json_value(json, "fixed_pixels");
  EXPECT_EQ(json_value(json, "samples"), 4 * (48 * 40 - fixed) + fixed) << json;
  // With --adaptive the top-ups follow the given map, not a re-map of the first pass.
  r = run_selective({"render", scene.string(), "--width", "48", "--height", "40", "--map",
                     (dir / "white.exr").string(), "--adaptive", "--quiet", "--out",
                     (dir / "g" / "shot.exr").string()},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json = slurp(dir / "g" / "shot.stats.json");
  EXPECT_NE(json.find("\"top_up_map\": \"given\""), std::string::npos) << json;
  EXPECT_EQ(json_value(json, "samples"), 4 * 48 * 40) << json;
  r = run_selective({"render", scene.string(), "--width", "40", "--height", "40", "--map",
                     (dir / "white.exr").string(), "--quiet", "--out",
                     (dir / "d" / "shot.exr").string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("is 48x40, the image 40x40"), std::string::npos) << r.err;
  EXPECT_TRUE(entries(dir / "d").empty());
}

// The default pipeline: the adaptive allocation at 4 mean spp (1 to 16), then the denoiser, the
// raw render kept beside the frame; --no-denoise gives the raw one alone, --aovs the features.
TEST(Cli, RenderDenoisesByDefaultAndKeepsTheRawFrameBeside) {
  TempDir dir("denoise");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const std::vector<std::string> common = {"render",   scene.string(), "--width", "48",
                                           "--height", "40",           "--quiet"};
  const auto run = [&](const std::string& folder, std::vector<std::string> extra) {
    std::vector<std::string> a = common;
    a.insert(a.end(), extra.begin(), extra.end());
    a.insert(a.end(), {"--out", (dir / folder / "shot.exr").string()});
    return run_selective(a, dir.path());
  };
  RunResult r = run("d", {});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(entries(dir / "d"), (std::vector<std::string>{"shot.exr", "shot.noisy.exr", "shot.png",
                                                          "shot.spp.png", "shot.stats.json"}));
  const std::string json = slurp(dir / "d" / "shot.stats.json");
  EXPECT_NE(json.find("\"adaptive\": true"), std::string::npos) << json;
  EXPECT_EQ(json_value(json, "max_spp"), 16) << json;
  EXPECT_NEAR(json_value(json, "mean_spp"), 4.0, 1e-3) << json;
  EXPECT_NE(json.find("\"denoised\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"denoiser\": \"a-trous"), std::string::npos) << json;
  EXPECT_NE(json.find("\"noisy_exr\": \"shot.noisy.exr\""), std::string::npos) << json;
  EXPECT_EQ(json_value(json, "denoise_passes"), 5) << json;
  EXPECT_GE(json_value(json, "denoise_s"), 0.0) << json;

  // --no-denoise: the raw frame alone. Its top-ups follow the raw noise, where a denoised
  // frame's follow what the denoiser will leave, so its samples differ from .noisy.exr's; the
  // budget is the same.
  r = run("raw", {"--no-denoise"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(entries(dir / "raw"),
            (std::vector<std::string>{"shot.exr", "shot.png", "shot.spp.png", "shot.stats.json"}));
  EXPECT_NE(slurp(dir / "raw" / "shot.stats.json").find("\"denoised\": false"), std::string::npos);
  const sel::ImageRGB raw = sel::read_rgb((dir / "raw" / "shot.exr").string());
  EXPECT_EQ(json_value(slurp(dir / "raw" / "shot.stats.json"), "samples"),
            json_value(json, "samples"));
  // The denoised frame is another image, close to a converged one. (This scene's direct light
  // is nearly noise-free at 4 spp; denoising's gain is measured in tests/denoise_filter_test
  // and the bench.)
  const sel::ImageRGB den = sel::read_rgb((dir / "d" / "shot.exr").string());
  EXPECT_NE(den.pixels, raw.pixels);
  r = run("ref", {"--spp", "1024", "--no-denoise"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const sel::ImageRGB ref = sel::read_rgb((dir / "ref" / "shot.exr").string());
  EXPECT_LT(sel::relmse(den, ref), 1e-3);
  EXPECT_GT(sel::ssim(sel::display_luminance(den), sel::display_luminance(ref)), 0.99);
  EXPECT_NEAR(sel::mean_luminance(den), sel::mean_luminance(ref), 0.05 * sel::mean_luminance(ref));

  // --aovs: the same colour with the feature buffers as named channels.
  r = run("aov", {"--aovs"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<sel::ImageF> ch = sel::read_channels(
      (dir / "aov" / "shot.exr").string(),
      {"R", "G", "B", "albedo.R", "normal.Y", "depth.Z", "emitted.G", "variance.Y", "samples.Y"});
  for (size_t i = 0; i < den.size(); ++i) ASSERT_EQ(ch[1].pixels[i], den.pixels[i].g) << i;
  double samples = 0, floor_up = 0;
  for (size_t i = 0; i < den.size(); ++i) {
    samples += ch[8].pixels[i];
    EXPECT_TRUE(ch[3].pixels[i] >= 0.f && ch[3].pixels[i] <= 1.f) << i;
    EXPECT_GE(ch[7].pixels[i], 0.f) << i;
    floor_up += ch[4].pixels[i] > 0.99f;
  }
  EXPECT_EQ(samples, 4.0 * 48 * 40);
  EXPECT_GT(floor_up, 100) << "the floor's normal is +y";
  EXPECT_NE(slurp(dir / "aov" / "shot.stats.json").find("\"aovs\": true"), std::string::npos);

  // Uniform renders are denoised too, and there the raw frame beside is the --no-denoise
  // render pixel for pixel.
  r = run("u", {"--spp", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run("ur", {"--spp", "4", "--no-denoise"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(sel::read_rgb((dir / "u" / "shot.noisy.exr").string()).pixels,
            sel::read_rgb((dir / "ur" / "shot.exr").string()).pixels);
  EXPECT_NE(sel::read_rgb((dir / "u" / "shot.exr").string()).pixels,
            sel::read_rgb((dir / "ur" / "shot.exr").string()).pixels);
  // --no-denoise with --aovs: the raw colour and the features.
  r = run("ra", {"--no-denoise", "--aovs"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(sel::read_channels((dir / "ra" / "shot.exr").string(), {"G"})[0].pixels.size(),
            raw.size());
  EXPECT_FALSE(fs::exists(dir / "ra" / "shot.noisy.exr"));
}

// A bare model without light gets the studio look; with --studio off it renders black, and
// render says so with the reason.
TEST(Cli, RenderWarnsOfANearlyBlackFrameAndSaysWhy) {
  TempDir dir("black");
  std::ofstream(dir / "quad.obj") << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";
  const std::string obj = (dir / "quad.obj").string();
  RunResult r = run_selective({"render", obj, "--width", "24", "--height", "24", "--spp", "2",
                               "--quiet", "--out", (dir / "lit.exr").string()},
                              dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("nearly black"), std::string::npos) << r.err;
  EXPECT_GT(sel::mean_luminance(sel::read_rgb((dir / "lit.exr").string())), 0.01);
  r = run_selective({"render", obj, "--width", "24", "--height", "24", "--spp", "2", "--quiet",
                     "--studio", "off", "--out", (dir / "dark.exr").string()},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: frame 0 renders nearly black (mean luminance 0): the scene has "
                       "no lights and nothing emits; a bare OBJ or glTF model takes --studio on"),
            std::string::npos)
      << r.err;
  r = run_selective({"render", obj, "--studio", "dim", "--out", (dir / "x.exr").string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--studio: expected auto, on or off, got \"dim\""), std::string::npos)
      << r.err;
  r = run_selective({"render", obj, "--gltf-lights", "watts", "--out", (dir / "x.exr").string()},
                    dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--gltf-lights: expected photometric or unitless"), std::string::npos)
      << r.err;
}

// Frames partitioned across runs agree with one run: a shard starting at frame 3 draws the
// frames before it for visibility (habituation) and gives bit-identical images.
TEST(Cli, RenderShardGivesTheFullRunsFrames) {
  TempDir dir("shard");
  const fs::path scene = write_scene(dir, "tiny.json", 6);
  const std::vector<std::string> common = {"--width", "32", "--height", "24", "--quiet",
                                           "--habituation-h", "0.05", "--habituation-a", "1"};
  std::vector<std::string> full = {"render", scene.string(), "--frames", "0-4", "--out",
                                   (dir / "full" / "f.####.exr").string()};
  std::vector<std::string> shard = {"render", scene.string(), "--frames", "3-4", "--out",
                                    (dir / "shard" / "f.####.exr").string()};
  full.insert(full.end(), common.begin(), common.end());
  shard.insert(shard.end(), common.begin(), common.end());
  ASSERT_EQ(run_selective(full, dir.path()).exit_code, 0);
  ASSERT_EQ(run_selective(shard, dir.path()).exit_code, 0);
  // EXR headers carry the time of writing, so the pixels are compared, not the files.
  auto pixels = [](const fs::path& p) { return sel::read_rgb(p.string()).pixels; };
  for (const char* f : {"f.0003", "f.0004"}) {
    EXPECT_EQ(pixels(dir / "full" / (std::string(f) + ".exr")),
              pixels(dir / "shard" / (std::string(f) + ".exr")))
        << f;
    EXPECT_EQ(slurp(dir / "full" / (std::string(f) + ".spp.png")),
              slurp(dir / "shard" / (std::string(f) + ".spp.png")))
        << f;
  }
  // Habituation matters here: frame 4's allocation differs from frame 0's.
  EXPECT_NE(slurp(dir / "full" / "f.0000.spp.png"), slurp(dir / "full" / "f.0004.spp.png"));
  // Frame 0 has no previous frame, so nothing moved: the snapshot drew no motion then.
  EXPECT_NE(slurp(dir / "full" / "f.0000.stats.json").find("\"motion_pass\": \"no\""),
            std::string::npos);
  EXPECT_NE(slurp(dir / "full" / "f.0004.stats.json").find("\"motion_pass\": \"yes\""),
            std::string::npos);
}

// A render killed mid-run, then run again with --resume: only complete files remain, only the
// missing frames are rendered, and the frames equal an uninterrupted run's.
TEST(Cli, RenderResumesAfterAKill) {
  TempDir dir("resume");
  const fs::path scene = write_scene(dir, "tiny.json", 4);
  const std::vector<std::string> common = {"render", scene.string(), "--width", "96",
                                           "--height", "72", "--max-spp", "64", "--quiet"};
  std::vector<std::string> whole = common, killed = common;
  whole.insert(whole.end(), {"--out", (dir / "whole" / "f.####.exr").string()});
  killed.insert(killed.end(), {"--out", (dir / "killed" / "f.####.exr").string()});
  ASSERT_EQ(run_selective(whole, dir.path()).exit_code, 0);

  // Kill it as soon as frame 0 is complete: it is then inside frame 1 (or, on a fast machine,
  // later; the checks below hold wherever it stopped).
  const Spawned s = spawn_selective(killed, dir.path());
  ASSERT_GT(s.pid, 0);
  const fs::path first = dir / "killed" / "f.0000.stats.json";
  for (int i = 0; i < 6000 && !fs::exists(first); ++i) usleep(5000);
  kill(s.pid, SIGKILL);
  // The kill must land while it renders, or this test tests nothing.
  ASSERT_EQ(finish(s).exit_code, 128 + SIGKILL) << "the render ended before the kill";
  ASSERT_TRUE(fs::exists(first));
  // What the kill left: complete frames, perhaps a frame's first files or temporaries.
  // Simulate the worst case too: a temporary of frame 2 and frame 3's EXR without its stats.
  std::ofstream(dir / "killed" / ".f.0002.tmp-99999-0.exr") << "partial";  // the writers' naming
  if (!fs::exists(dir / "killed" / "f.0003.stats.json"))
    std::ofstream(dir / "killed" / "f.0003.exr") << "partial";
  const std::string frame0_stats = slurp(first);

  std::vector<std::string> resumed = killed;
  resumed.push_back("--resume");
  resumed.erase(std::find(resumed.begin(), resumed.end(), "--quiet"));
  const RunResult r = run_selective(resumed, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skipped"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(first), frame0_stats) << "frame 0 was complete and must not be redone";
  EXPECT_EQ(entries(dir / "killed"), entries(dir / "whole"));  // no temporaries, nothing partial
  auto pixels = [](const fs::path& p) { return sel::read_rgb(p.string()).pixels; };
  for (const char* f : {"f.0000", "f.0001", "f.0002", "f.0003"}) {
    EXPECT_EQ(pixels(dir / "killed" / (std::string(f) + ".exr")),
              pixels(dir / "whole" / (std::string(f) + ".exr")))
        << f;
    EXPECT_EQ(slurp(dir / "killed" / (std::string(f) + ".spp.png")),
              slurp(dir / "whole" / (std::string(f) + ".spp.png")))
        << f;
  }
}

// kill -9 at seeded random moments of an animation render, each time resumed: after every kill
// each file under a final name is complete (the EXR and PNGs equal the uninterrupted run's, the
// stats are whole JSON), and the last resume leaves exactly the uninterrupted run's files.
// SELECTIVE_STRESS_KILLS sets the number of kills (default 4; tests/stress/run.sh uses more).
TEST(Cli, RenderSurvivesKillsAtRandomMoments) {
  TempDir dir("kills");
  const fs::path scene = write_scene(dir, "tiny.json", 5);
  const std::vector<std::string> common = {"render", scene.string(), "--width", "64",
                                           "--height", "48", "--max-spp", "32", "--quiet"};
  std::vector<std::string> whole = common, killed = common;
  whole.insert(whole.end(), {"--out", (dir / "whole" / "f.####.exr").string()});
  killed.insert(killed.end(), {"--out", (dir / "killed" / "f.####.exr").string(), "--resume"});
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_selective(whole, dir.path()).exit_code, 0);
  const double run_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();

  const char* env = std::getenv("SELECTIVE_STRESS_KILLS");
  const int kills = env ? std::max(1, std::atoi(env)) : 4;
  std::mt19937 rng(20261216);
  // Up to the length of a whole run: early kills land in start-up and the first frame, later
  // ones in the writes; every run resumes from where the last one stopped.
  // (0.8 of it: a run as quick as the timed one would otherwise finish before the latest kills.)
  std::uniform_real_distribution<double> delay(0.0, 0.8 * run_us);
  const fs::path out = dir / "killed";
  const std::vector<std::string> expected = entries(dir / "whole");
  const auto check_complete = [&](int round) {
    std::error_code ec;
    if (!fs::exists(out, ec)) return;
    for (const std::string& name : entries(out)) {
      SCOPED_TRACE("after kill " + std::to_string(round) + ": " + name);
      if (name[0] == '.') continue;  // a killed writer's temporary (removed on resume)
      ASSERT_NE(std::find(expected.begin(), expected.end(), name), expected.end());
      const fs::path got = out / name, want = dir / "whole" / name;
      if (name.ends_with(".exr")) {
        EXPECT_EQ(sel::read_rgb(got.string()).pixels, sel::read_rgb(want.string()).pixels);
      } else if (name.ends_with(".png")) {
        EXPECT_EQ(slurp(got), slurp(want));
      } else {
        const std::string j = slurp(got);
        EXPECT_TRUE(j.starts_with("{") && j.ends_with("}\n")) << j;
      }
    }
  };
  int killed_mid_run = 0;
  for (int k = 0; k < kills; ++k) {
    const Spawned sp = spawn_selective(killed, dir.path());
    ASSERT_GT(sp.pid, 0);
    usleep(useconds_t(delay(rng)));
    int status = 0;
    if (waitpid(sp.pid, &status, WNOHANG) == 0) {  // still running
      kill(sp.pid, SIGKILL);
      ++killed_mid_run;
    }
    finish(sp);  // reaps it (if not yet) and removes the captured output
    check_complete(k);
    if (HasFatalFailure()) return;
  }
  const RunResult r = run_selective(killed, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(entries(out), expected);  // every frame, no temporaries
  check_complete(kills);
  std::printf("[ kills    ] %d of %d landed while the render ran\n", killed_mid_run, kills);
  // The first kill comes before a whole run's time, into a run with every frame to do: at least
  // that one lands, or the test interrupted nothing.
  EXPECT_GE(killed_mid_run, 1);
}

// A second run into the same place stops before any work (exit 2, naming a file) and leaves
// every file as it was; --force replaces them, and render's --resume skips the complete frames.
TEST(Cli, ExistingOutputsAreKeptWithoutForce) {
  TempDir dir("force");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  const std::vector<std::vector<std::string>> commands = {
      {"render", scene.string(), "--width", "8", "--height", "6", "--spp", "1", "--quiet"},
      {"snapshot", scene.string(), "--width", "8", "--height", "6", "--quiet"},
      {"saliency", scene.string(), "--width", "16", "--height", "12", "--quiet"},
  };
  for (const std::vector<std::string>& c : commands) {
    SCOPED_TRACE(c[0]);
    const fs::path out = dir / ("out-" + c[0]);
    std::vector<std::string> args = c;
    args.insert(args.end(), {"--out", out.string() + "/"});
    ASSERT_EQ(run_selective(args, dir.path()).exit_code, 0);
    const std::vector<std::string> files = entries(out);
    std::map<std::string, std::string> before;
    for (const std::string& f : files) {
      // Mark each file, so that a rewrite with the same content would still show.
      std::ofstream(out / f, std::ios::app) << "mark";
      before[f] = slurp(out / f);
    }
    RunResult r = run_selective(args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err_lines(), 1u) << r.err;
    EXPECT_NE(r.err.find("\" exists (and " + std::to_string(files.size() - 1) + " more"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("--force overwrites"), std::string::npos) << r.err;
    EXPECT_EQ(entries(out), files);
    for (const std::string& f : files) EXPECT_EQ(slurp(out / f), before[f]) << f;
    if (c[0] == "render") {
      // The marked stats file no longer says how the frame was made: --resume refuses it
      // rather than count the frame complete, and keeps every file.
      std::vector<std::string> resume = args;
      resume.push_back("--resume");
      r = run_selective(resume, dir.path());
      EXPECT_EQ(r.exit_code, 2) << r.err;
      EXPECT_NE(r.err.find("it cannot be read"), std::string::npos) << r.err;
      for (const std::string& f : files) EXPECT_EQ(slurp(out / f), before[f]) << f;
    }
    args.push_back("--force");
    r = run_selective(args, dir.path());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(entries(out), files);
    for (const std::string& f : files) EXPECT_NE(slurp(out / f), before[f]) << f;
  }
}

TEST(Cli, RenderAnimationNamesFramesAndSummarises) {
  TempDir dir("anim");
  const fs::path scene = write_scene(dir, "tiny.json", 3);
  // No --out: out/<scene>.####.exr under the working directory, all three frames by default.
  RunResult r = run_selective(
      {"render", scene.string(), "--width", "8", "--height", "6", "--spp", "1"}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> expected;
  for (const char* f : {"0000", "0001", "0002"})
    for (const char* ext : {".exr", ".noisy.exr", ".png", ".spp.png", ".stats.json"})
      expected.push_back(std::string("tiny.") + f + ext);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(entries(dir / "out"), expected);
  const std::string json = slurp(dir / "out" / "tiny.0002.stats.json");
  EXPECT_EQ(json_value(json, "frame"), 2);
  EXPECT_EQ(json_value(json, "width"), 8);
  EXPECT_EQ(json_value(json, "samples"), 8 * 6);
  // Without --quiet, and stderr not a terminal (a log): a line per frame, then the summary,
  // which says the render is uniform (--spp alone asks for it). No bar, no \r.
  EXPECT_EQ(r.err_lines(), 4u) << r.err;
  EXPECT_EQ(r.err.rfind("selective render: frame 0 (1/3) -> out/tiny.0000.exr in ", 0), 0u)
      << r.err;
  EXPECT_NE(r.err.find(", ETA "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\nselective render: frame 2 (3/3) -> out/tiny.0002.exr in "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("\nselective render: tiny, 3 frames of 8x6, uniform 1 spp, denoised"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos);

  // A frame pattern with a sub-range.
  r = run_selective({"render", scene.string(), "--frames", "1-2", "--spp", "1", "--quiet", "--out",
                     "seq/f##.exr", "--no-denoise"},
                    dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> seq = entries(dir / "seq");
  EXPECT_EQ(seq, (std::vector<std::string>{"f01.exr", "f01.png", "f01.spp.png", "f01.stats.json",
                                           "f02.exr", "f02.png", "f02.spp.png", "f02.stats.json"}));
}

TEST(Cli, WriteFailureAfterValidationExitsOne) {
  TempDir dir("iofail");
  const fs::path scene = write_scene(dir, "tiny.json", 1);
  // The folder is writable, but a non-empty directory sits where the PNG must go (--force, or
  // the check for existing outputs would stop it first with exit code 2).
  fs::create_directories(dir / "o" / "x.png" / "keep");
  const RunResult r = run_selective(
      {"render", scene.string(), "--out", (dir / "o" / "x.exr").string(), "--quiet", "--force"},
      dir.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err_lines(), 1u) << r.err;
  EXPECT_EQ(
      r.err.rfind("selective render: cannot write \"" + (dir / "o" / "x.png").string() + "\"", 0),
      0u)
      << r.err;
  // The EXRs written before the failure stay (the raw one first); no temporaries.
  EXPECT_EQ(entries(dir / "o"), (std::vector<std::string>{"x.exr", "x.noisy.exr", "x.png"}));
}

// Final-quality frames: uniform renders above the 8-bit per-pixel counts, in passes.
TEST(Cli, RenderUniformAbove255Spp) {
  TempDir dir("spp1024");
  const fs::path scene = write_scene(dir, "still.json", 1);
  const RunResult r = run_selective(
      {"render", scene.string(), "--spp", "1024", "--width", "8", "--height", "6", "--out",
       (dir / "out" / "f.exr").string(), "--quiet"},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string stats = slurp(dir / "out" / "f.stats.json");
  EXPECT_EQ(json_value(stats, "spp"), 1024);
  EXPECT_EQ(json_value(stats, "samples"), 8 * 6 * 1024);
  EXPECT_EQ(json_value(stats, "camera_rays"), 8 * 6 * 1024);
  // The sample map is full scale everywhere.
  const sel::ImageF spp = sel::read_grey((dir / "out" / "f.spp.png").string());
  for (float v : spp.pixels) EXPECT_EQ(v, 1.f);
}
