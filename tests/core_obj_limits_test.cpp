// The OBJ reader's limits (core/obj_reader.h): a line longer than the limit is refused at the
// block it is found in, naming the file and the line, instead of the file being read whole; a
// file over the size limit is refused before it is read.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/obj_reader.h"
#include "core/scene_load.h"

namespace sel {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() /
         ("selective-obj-limits-" + std::to_string(::getpid()) + "-" + name);
}

std::string error_of(const fs::path& file, size_t max_line = kMaxObjLineBytes) {
  try {
    std::vector<std::string> warnings;
    read_obj_file(file, 1000, &warnings, max_line);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(ObjLimits, ALineLongerThanTheLimitIsRefused) {
  // 10 MB with no newline, as a large file that is not an OBJ: refused by the real limit.
  const fs::path file = temp_file("long.obj");
  {
    std::ofstream out(file, std::ios::binary);
    out << "v 0 0 0\nv 1 0 0\n# " << std::string(10'000'000, 'x');
  }
  const std::string e = error_of(file);
  EXPECT_NE(e.find(file.string() + ":3: a line longer than 1048576 bytes"), std::string::npos)
      << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << "one line";
  fs::remove(file);
}

TEST(ObjLimits, TheLimitIsOnTheLineNotTheFile) {
  // Many short lines, far more bytes than the (lowered) line limit, read as usual.
  const fs::path file = temp_file("many.obj");
  {
    std::ofstream out(file, std::ios::binary);
    for (int i = 0; i < 2000; ++i) out << "v " << i << " 0 0\n";
    out << "f 1 2 3\n";
  }
  EXPECT_EQ(error_of(file, 64), "");
  // The same file with one line over 64 bytes is refused at that line.
  {
    std::ofstream out(file, std::ios::app | std::ios::binary);
    out << "# " << std::string(100, 'c') << "\nf 1 2 3\n";
  }
  const std::string e = error_of(file, 64);
  EXPECT_NE(e.find(":2002: a line longer than 64 bytes"), std::string::npos) << e;
  fs::remove(file);
}

TEST(ObjLimits, AFileOverTheSizeLimitIsRefusedUnread) {
  EXPECT_EQ(kMaxObjFileBytes, uint64_t(2) << 30);  // docs/usage.md says so
  EXPECT_EQ(kMaxObjLineBytes, size_t(1) << 20);
  // A sparse file: its size without its blocks, so nothing of it is written or read.
  const fs::path file = temp_file("huge.obj");
  { std::ofstream out(file, std::ios::binary); }
  fs::resize_file(file, kMaxObjFileBytes + 1);
  const std::string e = error_of(file);
  EXPECT_EQ(e, file.string() + ": is 2147483649 bytes, more than the 2 GiB an OBJ or MTL file "
                               "may be");
  // A scene file may be 4 GiB (a .glb's own limit).
  const fs::path scene = temp_file("huge.json");
  { std::ofstream out(scene, std::ios::binary); }
  fs::resize_file(scene, (uint64_t(4) << 30) + 1);
  try {
    read_scene_file(scene.string());
    ADD_FAILURE() << "read";
  } catch (const SceneError& err) {
    EXPECT_NE(std::string(err.what()).find("more than the 4 GiB a scene file may be"),
              std::string::npos)
        << err.what();
  }
  fs::remove(file);
  fs::remove(scene);
}

}  // namespace
}  // namespace sel
