#include "app/output_paths.h"

#include <algorithm>
#include <array>
#include <cctype>

#include "app/cli.h"

namespace sel::app {

namespace {

constexpr int kRangeDigits = 4;  // "####": 10000 frames at 24 fps is seven minutes

std::string lower(std::string_view s) {
  std::string r(s);
  std::transform(r.begin(), r.end(), r.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return r;
}

// Extension of the file-name part, including the dot; "" for none or a dot file like ".exr".
std::string_view extension(std::string_view file_name) {
  const size_t dot = file_name.rfind('.');
  if (dot == std::string_view::npos || dot == 0) return {};
  return file_name.substr(dot);
}

}  // namespace

bool is_image_extension(std::string_view ext) {
  static constexpr std::array<std::string_view, 9> kImages = {
      ".exr", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".hdr", ".bmp", ".tga"};
  const std::string e = lower(ext);
  return std::find(kImages.begin(), kImages.end(), e) != kImages.end();
}

std::string zero_padded(int value, int digits) {
  std::string s = std::to_string(value);
  if (int(s.size()) < digits) s.insert(0, size_t(digits) - s.size(), '0');
  return s;
}

std::string OutputPattern::base(int frame) const {
  return digits > 0 ? prefix + zero_padded(frame, digits) + suffix : prefix + suffix;
}

FramePaths OutputPattern::paths(int frame) const {
  const std::string b = base(frame);
  return {b + ".exr", b + ".png", b + ".spp.png", b + ".stats.json", b + ".noisy.exr"};
}

std::string OutputPattern::describe() const {
  return prefix + std::string(size_t(digits), '#') + suffix + ".exr";
}

std::string OutputPattern::directory() const {
  const size_t slash = prefix.rfind('/');
  if (slash == std::string::npos) return {};
  return slash == 0 ? "/" : prefix.substr(0, slash);
}

OutputPattern split_frame_field(std::string_view path) {
  OutputPattern p;
  const size_t slash = path.rfind('/');
  const size_t start = slash == std::string_view::npos ? 0 : slash + 1;
  const size_t last_hash = path.rfind('#');
  if (last_hash == std::string_view::npos || last_hash < start) {
    p.prefix = std::string(path);
    return p;
  }
  size_t first_hash = last_hash;
  while (first_hash > start && path[first_hash - 1] == '#') --first_hash;
  p.prefix = std::string(path.substr(0, first_hash));
  p.digits = int(last_hash - first_hash + 1);
  p.suffix = std::string(path.substr(last_hash + 1));
  return p;
}

OutputPattern make_output_pattern(std::string_view out, std::string_view scene_name,
                                  bool frame_range, bool out_is_directory) {
  OutputPattern p;
  const std::string name(scene_name);
  if (out.empty() || out_is_directory || out.back() == '/') {
    std::string dir = out.empty() ? std::string("out") : std::string(out);
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    p.prefix = (dir == "/" ? dir : dir + "/") + name;
    if (frame_range) {
      p.prefix += '.';
      p.digits = kRangeDigits;
    }
    return p;
  }

  const size_t slash = out.rfind('/');
  const std::string dir(slash == std::string_view::npos ? std::string_view()
                                                        : out.substr(0, slash + 1));
  std::string file(slash == std::string_view::npos ? out : out.substr(slash + 1));

  // The extension of one of the frame's images picks their shared base name; any other image
  // format is refused, since render writes EXR and PNG only.
  const std::string ext = lower(extension(file));
  if (is_image_extension(ext) && ext != ".exr" && ext != ".png")
    throw UsageError("--out: names the frame's files (<base>.exr, <base>.png, <base>.spp.png, "
                     "<base>.stats.json), so it ends in .exr, .png or no extension, got \"" +
                     std::string(out) + "\"");
  if (ext == ".exr" || ext == ".png") file.resize(file.size() - ext.size());

  if (file.find('#') != std::string::npos) {
    p = split_frame_field(dir + file);
  } else if (frame_range) {
    p.prefix = dir + file + ".";
    p.digits = kRangeDigits;
  } else {
    p.prefix = dir + file;
  }
  return p;
}

}  // namespace sel::app
