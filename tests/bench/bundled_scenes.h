// The bundled scenes the benchmarks run on, by name: scenes/NAME.json, or scenes/NAME.glb for
// the glTF one (made by scenes/tools/make_gltf_scene.py), loaded with the image decoder the
// commands use so that textures are there.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "core/scene_load.h"

namespace sel::bench {

inline constexpr const char* kBundledScenes[] = {"cornell", "test_room", "corridor",
                                                 "tables",  "kitchen",   "courtyard"};

// The file of bundled scene `name`, or "" when there is none.
inline std::string bundled_scene_path(const std::string& name) {
  for (const char* ext : {".json", ".glb"}) {
    const std::string p = SELECTIVE_SOURCE_DIR "/scenes/" + name + ext;
    if (std::filesystem::is_regular_file(p)) return p;
  }
  return {};
}

inline Scene load_bundled_scene(const std::string& name, SceneLoadOptions options = {},
                                std::vector<std::string>* warnings = nullptr) {
  options.decode_image = decode_image;
  const std::string path = bundled_scene_path(name);
  if (path.empty())
    throw SceneError(SELECTIVE_SOURCE_DIR "/scenes/" + name + ": no such bundled scene");
  return load_scene(path, options, warnings);
}

}  // namespace sel::bench
