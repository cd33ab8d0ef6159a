// libFuzzer target: glTF 2.0 files (src/core/gltf_load.cpp through load_scene). An input that
// starts with the GLB magic "glTF" is written as m.glb; any other is glTF JSON, written as
// m.gltf, optionally followed by a line "%%BIN%%" and the bytes of m.bin (which the JSON can
// name as a buffer's uri). Every input must either load or raise a SceneError naming the file;
// anything else (another exception, a crash, a sanitizer report, a hang, a large allocation)
// is a bug.
#include <cstdint>
#include <string_view>

#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path dir = fuzz::scratch_dir("fuzz-gltf");
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  if (input.substr(0, 4) == "glTF") {
    fuzz::write_file(dir / "m.glb", input);
    fuzz::load_must_succeed_or_name(dir / "m.glb");
    return 0;
  }
  fuzz::write_parts(dir, input, "%%BIN%%", "m.gltf", "m.bin");
  fuzz::load_must_succeed_or_name(dir / "m.gltf");
  return 0;
}
