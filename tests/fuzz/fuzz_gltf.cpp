// libFuzzer target: glTF 2.0 files (src/core/gltf_load.cpp through load_scene). An input that
// starts with the GLB magic "glTF" is written as m.glb; any other is glTF JSON, written as
// m.gltf, optionally followed by a line "%%BIN%%" and the bytes of m.bin (which the JSON can
// name as a buffer's uri). Every input must either load or raise a SceneError naming the file;
// anything else (another exception, a crash, a sanitizer report, a hang, a large allocation)
// is a bug.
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

void write(const std::filesystem::path& p, std::string_view bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "fuzz_gltf: cannot write %s\n", p.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() /
                              ("selective-fuzz-gltf-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::filesystem::path file;
  if (input.substr(0, 4) == "glTF") {
    file = dir / "m.glb";
    write(file, input);
  } else {
    constexpr std::string_view kSplit = "\n%%BIN%%\n";
    const size_t split = input.find(kSplit);
    file = dir / "m.gltf";
    write(file, input.substr(0, split));
    write(dir / "m.bin",
          split == std::string_view::npos ? std::string_view() : input.substr(split + kSplit.size()));
  }
  sel::SceneLoadOptions options;
  options.max_triangles = size_t(1) << 20;
  std::vector<std::string> warnings;
  try {
    sel::Scene scene = sel::load_scene(file.string(), options, &warnings);
  } catch (const sel::SceneError& e) {
    if (std::string_view(e.what()).rfind(file.string(), 0) != 0) {
      std::fprintf(stderr, "glTF error without the file name: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a SceneError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
