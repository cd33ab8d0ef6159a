// libFuzzer target: bare OBJ files and their MTL. The input is OBJ text, optionally followed by
// a line "%%MTL%%" and the text of m.mtl (which the OBJ part can load with "mtllib m.mtl").
// Every input must either load or raise SceneError; anything else is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/scene_load.h"

namespace {

void write(const std::filesystem::path& p, std::string_view text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(text.data(), std::streamsize(text.size()));
  if (!out) {
    std::fprintf(stderr, "fuzz_obj: cannot write %s\n", p.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() /
                              ("selective-fuzz-obj-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSplit = "\n%%MTL%%\n";
  const size_t split = input.find(kSplit);
  write(dir / "m.obj", input.substr(0, split));
  write(dir / "m.mtl",
        split == std::string_view::npos ? std::string_view() : input.substr(split + kSplit.size()));
  sel::SceneLoadOptions options;
  options.max_triangles = size_t(1) << 20;
  std::vector<std::string> warnings;
  try {
    sel::Scene scene = sel::load_scene((dir / "m.obj").string(), options, &warnings);
  } catch (const sel::SceneError& e) {
    if (std::string_view(e.what()).find("m.obj") == std::string_view::npos) {
      std::fprintf(stderr, "OBJ error without the file name: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a SceneError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
