// libFuzzer target: bare OBJ files and their MTL. The input is OBJ text, optionally followed by
// a line "%%MTL%%" and the text of m.mtl (which the OBJ part can load with "mtllib m.mtl").
// Every input must either load or raise SceneError naming m.obj; anything else is a bug.
#include <cstdint>
#include <string_view>

#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path dir = fuzz::scratch_dir("fuzz-obj");
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  fuzz::write_parts(dir, input, "%%MTL%%", "m.obj", "m.mtl");
  fuzz::load_must_succeed_or_name(dir / "m.obj");
  return 0;
}
