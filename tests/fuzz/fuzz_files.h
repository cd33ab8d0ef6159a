// What the fuzz targets that load real files share: a scratch folder per process, writing an
// input's parts into it, and the rule every load must keep (load, or raise a SceneError naming
// the file; anything else aborts, which libFuzzer reports as a crash with the input).
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/scene_load.h"

namespace fuzz {

inline std::filesystem::path scratch_dir(const char* target) {
  std::filesystem::path d = std::filesystem::temp_directory_path() /
                            ("selective-" + std::string(target) + "-" + std::to_string(getpid()));
  std::filesystem::create_directories(d);
  return d;
}

inline void write_file(const std::filesystem::path& p, std::string_view bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", p.c_str());
    std::abort();
  }
}

// The input up to a line `marker` into dir/first, the rest (or nothing) into dir/second.
inline void write_parts(const std::filesystem::path& dir, std::string_view input,
                        std::string_view marker, const char* first, const char* second) {
  const std::string line = "\n" + std::string(marker) + "\n";
  const size_t split = input.find(line);
  write_file(dir / first, input.substr(0, split));
  write_file(dir / second, split == std::string_view::npos ? std::string_view()
                                                           : input.substr(split + line.size()));
}

// A million triangles instead of 2^27: the limit itself is tested elsewhere, and the fuzzer
// should spend its time exploring, not filling gigabytes legitimately asked for.
inline void load_must_succeed_or_name(const std::filesystem::path& file) {
  sel::SceneLoadOptions options;
  options.max_triangles = size_t(1) << 20;
  // A stand-in for OpenImageIO (not linked here, and not ours to fuzz): any non-empty bytes are
  // one grey texel, so the texture and sampler checks after decoding are explored too.
  options.decode_image = [](const unsigned char* data, size_t size, sel::DecodedImage* out,
                            std::string* error) {
    if (size == 0 || data[0] == 0) {
      *error = "not an image";
      return false;
    }
    out->width = out->height = 1;
    out->rgba = {data[0], data[0], data[0], 255};
    return true;
  };
  std::vector<std::string> warnings;
  try {
    sel::Scene scene = sel::load_scene(file.string(), options, &warnings);
  } catch (const sel::SceneError& e) {
    if (std::string_view(e.what()).find(file.filename().string()) == std::string_view::npos) {
      std::fprintf(stderr, "error without the file name: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a SceneError: %s\n", e.what());
    std::abort();
  }
}

}  // namespace fuzz
