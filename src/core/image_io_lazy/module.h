// core/image_io.h's functions as a table, so that the selective binary can load OpenImageIO
// (about 260 shared libraries, 0.35 s of CPU at start-up) when it first reads or writes an image
// rather than at every start. The module selective_image_io.so (core/image_io.cpp and
// module.cpp, linked to OpenImageIO) exports the table; the binary's loader.cpp defines
// image_io.h's functions by calling through it. Tests and benchmarks link image_io.cpp directly
// (sel_core_io). A folder of its own, so that the globs of src/core/*.cpp (sel_core, the fuzz
// targets' core) do not take these files.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/image_io.h"

namespace sel {

// The module's file name; the loader looks for it in the binary's directory.
inline constexpr const char* kImageIoModule = "selective_image_io.so";

struct ImageIoTable {
  size_t size = sizeof(ImageIoTable);  // the module's: both halves must come from one build
  void (*write_exr_rgb)(const std::string&, const ImageRGB&);
  void (*write_exr_grey)(const std::string&, const ImageF&);
  void (*write_exr_channels)(const std::string&, int, int, const std::vector<std::string>&,
                             const std::vector<const float*>&);
  void (*write_png_rgb)(const std::string&, const ImageRGB&);
  void (*write_png_grey)(const std::string&, const ImageF&, float);
  ImageRGB (*read_rgb)(const std::string&);
  ImageF (*read_grey)(const std::string&);
  std::vector<ImageF> (*read_channels)(const std::string&, const std::vector<std::string>&);
  ImageSize (*read_image_size)(const std::string&);
  bool (*decode_image)(const unsigned char*, size_t, DecodedImage*, std::string*);
  std::string (*temporary_path_for)(const std::string&);
  void (*remove_stale_temporaries)(const std::string&);
  void (*remove_temporaries_on_termination)();
  // Construct and destroy an InFlightTemporary in place (the module holds the slots).
  void (*in_flight_construct)(InFlightTemporary*, const std::string&);
  void (*in_flight_destroy)(InFlightTemporary*);
  void (*set_overwrite_allowed)(bool);
  void (*commit_temporary)(const std::string&, const std::string&);
  void (*ensure_parent_dir)(const std::string&);
  void (*write_file_atomic)(const std::string&, const void*, size_t);
};

}  // namespace sel

// The module's one exported entry point.
extern "C" const sel::ImageIoTable* selective_image_io_table();
