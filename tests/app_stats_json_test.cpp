// JSON writing for stats files, the atomic text writer, and the progress line's formatting and
// pacing (app/stats_json.h, app/progress.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/progress.h"
#include "app/stats_json.h"
#include "core/image_io.h"

namespace fs = std::filesystem;
using namespace sel::app;

TEST(StatsJson, EscapesStrings) {
  EXPECT_EQ(json_string("plain"), "\"plain\"");
  EXPECT_EQ(json_string("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(json_string("\n\t\r\b\f"), "\"\\n\\t\\r\\b\\f\"");
  EXPECT_EQ(json_string(std::string("\x01\x1f", 2)), "\"\\u0001\\u001f\"");
  EXPECT_EQ(json_string(std::string("nul\0x", 5)), "\"nul\\u0000x\"");
  EXPECT_EQ(json_string("/slash/ok"), "\"/slash/ok\"");
  // Valid UTF-8 passes through; invalid bytes (a Latin-1 file name) become U+FFFD.
  EXPECT_EQ(json_string("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"),
            "\"caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80\"");
  EXPECT_EQ(json_string("caf\xe9"), "\"caf\\ufffd\"");
  EXPECT_EQ(json_string("\xc0\xaf"), "\"\\ufffd\\ufffd\"");             // overlong '/'
  EXPECT_EQ(json_string("\xed\xa0\x80"), "\"\\ufffd\\ufffd\\ufffd\"");  // surrogate
  EXPECT_EQ(json_string("\xe2\x82"), "\"\\ufffd\\ufffd\"");             // truncated
}

TEST(StatsJson, NumbersRoundTripAndNonFiniteIsNull) {
  EXPECT_EQ(json_number(0.1), "0.1");
  EXPECT_EQ(json_number(3.0), "3");
  EXPECT_EQ(std::stod(json_number(1.0 / 3.0)), 1.0 / 3.0);
  EXPECT_EQ(json_number(1e-300), "1e-300");
  EXPECT_EQ(json_number(NAN), "null");
  EXPECT_EQ(json_number(INFINITY), "null");
}

TEST(StatsJson, FrameStatsHasEveryKeyOnce) {
  FrameStats s;
  s.scene = "say \"hi\"";
  s.frame = 3;
  s.width = 16;
  s.trace.samples = 512;
  s.trace.camera_rays = 512;
  s.trace.extension_rays = 100;
  s.trace.shadow_rays = 50;
  s.trace.trace_s = 0.5;
  const std::string j = frame_stats_json(s);
  for (const char* key : {"scene",
                          "scene_path",
                          "mode",
                          "frame",
                          "width",
                          "height",
                          "spp",
                          "max_depth",
                          "seed",
                          "threads",
                          "load_s",
                          "build_s",
                          "set_frame_s",
                          "trace_s",
                          "write_s",
                          "total_s",
                          "samples",
                          "camera_rays",
                          "extension_rays",
                          "shadow_rays",
                          "rays",
                          "rays_per_s",
                          "nonfinite_samples",
                          "exr",
                          "png",
                          "spp_png",
                          "spp_png_white",
                          "settings",
                          "files"}) {
    std::string quoted = "\"";  // built in steps: GCC 12 warns falsely (-Wrestrict) on "x" + s
    quoted += key;
    quoted += "\": ";
    const size_t at = j.find(quoted);
    EXPECT_NE(at, std::string::npos) << key;
    EXPECT_EQ(j.find(quoted, at + 1), std::string::npos) << key << " twice";
  }
  EXPECT_NE(j.find("\"scene\": \"say \\\"hi\\\"\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"rays\": 662,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"rays_per_s\": 1324,"), std::string::npos) << j;
  EXPECT_EQ(j.front(), '{');
  EXPECT_EQ(j.substr(j.size() - 2), "}\n");
}

TEST(StatsJson, AtomicTextWrite) {
  const fs::path dir = fs::temp_directory_path() / ("selective-json-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string p = (dir / "a.stats.json").string();
  write_text_file_atomic(p, "{\"x\": 1}\n");
  write_text_file_atomic(p, "{\"x\": 2}\n");  // replaces
  std::stringstream text;
  text << std::ifstream(p).rdbuf();
  EXPECT_EQ(text.str(), "{\"x\": 2}\n");
  size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1u);  // no temporary left

  const std::string missing = (dir / "no" / "x.json").string();
  try {
    write_text_file_atomic(missing, "{}");
    FAIL() << "expected IoError";
  } catch (const sel::IoError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  // The rename fails onto a non-empty directory: the temporary must go.
  fs::create_directories(dir / "d.json" / "keep");
  EXPECT_THROW(write_text_file_atomic((dir / "d.json").string(), "{}"), sel::IoError);
  entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2u);
  fs::remove_all(dir);
}

TEST(Progress, FormatsLine) {
  ProgressState s;
  s.frames_done = 2;
  s.frame_count = 10;
  s.samples_total = 10'000'000;
  s.samples_done = 2'500'000;
  s.elapsed_s = 2.0;
  // 1.25M samples/s, 7.5M left: 6 s.
  EXPECT_EQ(format_progress(s), "2/10 frames   25.0%  1.25M samples/s  ETA 0:06");
  s.samples_done = s.samples_total;
  s.frames_done = 10;
  EXPECT_EQ(format_progress(s), "10/10 frames  100.0%  5.00M samples/s");
  s.samples_done = 0;
  s.frames_done = 0;
  EXPECT_EQ(format_progress(s), "0/10 frames    0.0%  0 samples/s");
}

TEST(Progress, Durations) {
  EXPECT_EQ(format_duration(0), "0:00");
  EXPECT_EQ(format_duration(7.4), "0:07");
  EXPECT_EQ(format_duration(754), "12:34");
  EXPECT_EQ(format_duration(3723), "1:02:03");
  EXPECT_EQ(format_duration(NAN), "?");
}

TEST(Progress, ThrottleWaitsASecondThenTenPerSecond) {
  ProgressThrottle t(1.0, 0.1);
  EXPECT_FALSE(t.due(0.0));
  EXPECT_FALSE(t.due(0.99));
  EXPECT_TRUE(t.due(1.0));
  EXPECT_FALSE(t.due(1.05));
  EXPECT_TRUE(t.due(1.11));
  int draws = 0;
  for (int i = 0; i < 1000; ++i) draws += t.due(2.0 + i * 0.001) ? 1 : 0;  // one second of calls
  EXPECT_GE(draws, 9);
  EXPECT_LE(draws, 11);
}
