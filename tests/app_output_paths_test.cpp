// Output naming rules of `selective render` (app/output_paths.h), one case per rule.
#include <gtest/gtest.h>

#include "app/cli.h"
#include "app/output_paths.h"

using namespace sel::app;

namespace {

std::string exr(std::string_view out, bool range, int frame, bool is_dir = false,
                std::string_view scene = "cornell") {
  return make_output_pattern(out, scene, range, is_dir).paths(frame).exr;
}

}  // namespace

TEST(OutputPaths, DefaultsToOutFolder) {
  EXPECT_EQ(exr("", false, 0), "out/cornell.exr");
  EXPECT_EQ(exr("", true, 7), "out/cornell.0007.exr");
  EXPECT_EQ(exr("", true, 123456), "out/cornell.123456.exr");  // never truncated
}

TEST(OutputPaths, AllFourFilesShareTheBase) {
  const FramePaths p = make_output_pattern("renders/a.exr", "x", false, false).paths(0);
  EXPECT_EQ(p.exr, "renders/a.exr");
  EXPECT_EQ(p.png, "renders/a.png");
  EXPECT_EQ(p.spp_png, "renders/a.spp.png");
  EXPECT_EQ(p.stats_json, "renders/a.stats.json");
}

TEST(OutputPaths, ExplicitFileForOneFrame) {
  EXPECT_EQ(exr("out/cornell.exr", false, 3), "out/cornell.exr");
  EXPECT_EQ(exr("shot.EXR", false, 0), "shot.exr");  // extension matched case-insensitively
  EXPECT_EQ(exr("shot", false, 0), "shot.exr");
  EXPECT_EQ(exr("v1.2/shot.final", false, 0), "v1.2/shot.final.exr");  // not an image extension
}

TEST(OutputPaths, HashRunIsTheZeroPaddedFrame) {
  EXPECT_EQ(exr("seq/f####.exr", true, 42), "seq/f0042.exr");
  EXPECT_EQ(exr("seq/f#.exr", true, 42), "seq/f42.exr");
  EXPECT_EQ(exr("seq/f######_beauty.exr", true, 5), "seq/f000005_beauty.exr");
  EXPECT_EQ(exr("seq/f####.exr", false, 9), "seq/f0009.exr");  // one frame, pattern still used
  // Only the last run of the file name is the field; a '#' in a folder is literal.
  EXPECT_EQ(exr("take#1/a##b###.exr", true, 3), "take#1/a##b003.exr");
}

// --map's frame field: the same rule, on any file name (extension kept).
TEST(OutputPaths, FrameFieldOfAnyPath) {
  EXPECT_EQ(split_frame_field("maps/s.####.png").base(7), "maps/s.0007.png");
  EXPECT_EQ(split_frame_field("take#1/map.exr").digits, 0);  // a '#' in a folder is literal
  EXPECT_EQ(split_frame_field("take#1/map.exr").base(3), "take#1/map.exr");
  EXPECT_EQ(split_frame_field("take#1/m##.exr").base(3), "take#1/m03.exr");
  EXPECT_EQ(split_frame_field("##").base(12), "12");
}

TEST(OutputPaths, RangeWithoutPatternGetsFrameInserted) {
  EXPECT_EQ(exr("out/anim.exr", true, 12), "out/anim.0012.exr");
  EXPECT_EQ(exr("anim", true, 0), "anim.0000.exr");
}

TEST(OutputPaths, DirectoryMeansSceneNameInside) {
  EXPECT_EQ(exr("renders/", false, 0), "renders/cornell.exr");
  EXPECT_EQ(exr("renders//", false, 0), "renders/cornell.exr");
  EXPECT_EQ(exr("renders", false, 0, true), "renders/cornell.exr");  // existing folder
  EXPECT_EQ(exr("renders", true, 2, true), "renders/cornell.0002.exr");
  EXPECT_EQ(exr("/", false, 0), "/cornell.exr");
  EXPECT_EQ(exr("renders", false, 0, false), "renders.exr");  // not a folder: a file name
}

TEST(OutputPaths, HashInSceneNameIsLiteral) {
  EXPECT_EQ(exr("", false, 5, false, "room#2"), "out/room#2.exr");
  EXPECT_EQ(exr("", true, 5, false, "room#2"), "out/room#2.0005.exr");
}

// The PNG is one of the frame's files, so .png names the same base as .exr does.
TEST(OutputPaths, PngNamesTheBaseAsExrDoes) {
  EXPECT_EQ(make_output_pattern("out/a.png", "x", false, false).paths(0).exr, "out/a.exr");
  EXPECT_EQ(make_output_pattern("out/a.PNG", "x", false, false).paths(0).png, "out/a.png");
  EXPECT_EQ(make_output_pattern("out/a.####.png", "x", true, false).paths(3).exr,
            "out/a.0003.exr");
}

TEST(OutputPaths, OtherImageExtensionsAreRefused) {
  EXPECT_THROW(make_output_pattern("out/a.JPG", "x", false, false), UsageError);
  try {
    make_output_pattern("a.tiff", "x", false, false);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--out"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a.tiff"), std::string::npos) << e.what();
  }
}

TEST(OutputPaths, DirectoryAndDescription) {
  EXPECT_EQ(make_output_pattern("", "c", true, false).directory(), "out");
  EXPECT_EQ(make_output_pattern("a/b/c.exr", "c", false, false).directory(), "a/b");
  EXPECT_EQ(make_output_pattern("c.exr", "c", false, false).directory(), "");
  EXPECT_EQ(make_output_pattern("/c.exr", "c", false, false).directory(), "/");
  EXPECT_EQ(make_output_pattern("a/####.exr", "c", true, false).directory(), "a");
  EXPECT_EQ(make_output_pattern("", "c", true, false).describe(), "out/c.####.exr");
  EXPECT_EQ(make_output_pattern("s/f##x", "c", true, false).describe(), "s/f##x.exr");
}

TEST(OutputPaths, ZeroPadded) {
  EXPECT_EQ(zero_padded(0, 4), "0000");
  EXPECT_EQ(zero_padded(42, 4), "0042");
  EXPECT_EQ(zero_padded(12345, 4), "12345");
  EXPECT_EQ(zero_padded(7, 0), "7");
}
