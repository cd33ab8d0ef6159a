// Output file names for rendered frames. Pure functions (the one fact they need from the file
// system, whether --out names an existing directory, is passed in) so the rules are unit-tested.
//
// Rules for `--out PATH` in render and farm (PATH names the frame's files; every other command's
// --out is a folder, folder_option in app/commands.h):
// - not given: out/<scene>.exr, or out/<scene>.####.exr when the scene has several frames;
// - an existing directory, or ending in '/': PATH/<scene>.exr (or PATH/<scene>.####.exr);
// - a run of '#' in the file name (the last run, if several) is replaced by the frame number,
//   zero-padded to the run's length (wider numbers are not cut);
// - a scene with several frames (or a range) without '#' gets ".####" before the extension;
// - ".exr" or ".png" is optional and only names the base; another image extension (.jpg, ...)
//   is refused, since render writes EXR and PNG only.
// Each frame writes <base>.exr, <base>.png, <base>.spp.png and <base>.stats.json, and when the
// frame is denoised its raw render as <base>.noisy.exr.
#pragma once

#include <string>
#include <string_view>

namespace sel::app {

struct FramePaths {
  std::string exr;         // linear radiance, float32
  std::string png;         // sRGB display image
  std::string spp_png;     // samples per pixel, n / max as grey
  std::string stats_json;  // per-frame statistics
  std::string noisy_exr;   // the raw render of a denoised frame
};

// A base path with an optional frame-number field, kept apart from the literal text so that a
// '#' in a scene name or a directory is never mistaken for the field.
struct OutputPattern {
  std::string prefix;  // everything before the frame number
  int digits = 0;      // width of the frame number; 0 = no frame number
  std::string suffix;  // after the frame number, without the ".exr"

  std::string base(int frame) const;  // path without extension
  FramePaths paths(int frame) const;
  std::string describe() const;   // e.g. "out/cornell.####.exr", for messages
  std::string directory() const;  // folder the files go to ("" = current directory)
};

// PATH split at the last run of '#' in its file name (never in a folder name): the frame field.
// No '#': prefix is PATH, digits 0.
OutputPattern split_frame_field(std::string_view path);

// Throws UsageError (app/cli.h) for a PATH whose extension is another image format.
OutputPattern make_output_pattern(std::string_view out, std::string_view scene_name,
                                  bool frame_range, bool out_is_directory);

// Whether `ext` (".JPG", ".exr", ...; any case) is an image format's: the one list behind both
// --out rules (render refuses the formats it does not write; the folder commands refuse every
// file-like name).
bool is_image_extension(std::string_view ext);

// "0042" for (42, 4); "12345" for (12345, 4).
std::string zero_padded(int value, int digits);

}  // namespace sel::app
