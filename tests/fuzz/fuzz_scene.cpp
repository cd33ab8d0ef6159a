// libFuzzer target: the JSON scene parser. Every input must either load or raise SceneError
// (the "file:line:col: message" the CLI prints with exit code 2); any other exception, a crash,
// a sanitizer report, a hang or a large allocation is a bug.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "core/scene_load.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The scene "lives" in the OBJ test folder, so mesh references such as "cube.obj" resolve.
  static const std::string path = std::string(SELECTIVE_FUZZ_MESH_DIR) + "/fuzz.json";
  // A million triangles instead of 2^27: the limit itself is tested elsewhere, and the fuzzer
  // should spend its time exploring, not filling gigabytes legitimately asked for.
  sel::SceneLoadOptions options;
  options.max_triangles = size_t(1) << 20;
  std::vector<std::string> warnings;
  try {
    sel::Scene scene = sel::parse_scene_json(
        std::string_view(reinterpret_cast<const char*>(data), size), path, options, &warnings);
  } catch (const sel::SceneError& e) {
    const std::string_view msg = e.what();
    // Every message names the file it is about.
    if (msg.find(".json") == std::string_view::npos && msg.find(".obj") == std::string_view::npos &&
        msg.find(".mtl") == std::string_view::npos) {
      std::fprintf(stderr, "scene error without a file name: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a SceneError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
