#include "app/stats_json.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "core/image_io.h"

namespace sel::app {

namespace fs = std::filesystem;

namespace {

// Length of the valid UTF-8 sequence starting at s[i], or 0 if it is not one (overlong forms,
// surrogates and code points above U+10FFFF included).
size_t utf8_sequence_length(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  size_t n = 0;
  uint32_t cp = 0;
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
    cp = c & 0x1F;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    cp = c & 0x0F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    cp = c & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b(i + k) & 0x3F);
  }
  if ((n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) || cp > 0x10FFFF ||
      (cp >= 0xD800 && cp <= 0xDFFF))
    return 0;
  return n;
}

}  // namespace

std::string json_string(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      const size_t n = utf8_sequence_length(s, i);
      if (n == 0) {
        out += "\\ufffd";
        ++i;
      } else {
        out.append(s.substr(i, n));
        i += n;
      }
      continue;
    }
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          static const char kHex[] = "0123456789abcdef";
          out += "\\u00";
          out += kHex[c >> 4];
          out += kHex[c & 15];
        } else {
          out += char(c);
        }
    }
    ++i;
  }
  out += '"';
  return out;
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

JsonObject& JsonObject::add_raw(std::string_view key, std::string value) {
  if (!body_.empty()) body_ += ",\n";
  body_ += "  ";
  body_ += json_string(key);
  body_ += ": ";
  body_ += value;
  return *this;
}

JsonObject& JsonObject::add_string(std::string_view key, std::string_view value) {
  return add_raw(key, json_string(value));
}
JsonObject& JsonObject::add_int(std::string_view key, int64_t value) {
  return add_raw(key, std::to_string(value));
}
JsonObject& JsonObject::add_uint(std::string_view key, uint64_t value) {
  return add_raw(key, std::to_string(value));
}
JsonObject& JsonObject::add_number(std::string_view key, double value) {
  return add_raw(key, json_number(value));
}
JsonObject& JsonObject::add_bool(std::string_view key, bool value) {
  return add_raw(key, value ? "true" : "false");
}

std::string JsonObject::str() const { return body_.empty() ? "{}\n" : "{\n" + body_ + "\n}\n"; }

std::string frame_stats_json(const FrameStats& s) {
  JsonObject j;
  j.add_string("scene", s.scene)
      .add_string("scene_path", s.scene_path)
      .add_string("mode", s.mode)
      .add_int("frame", s.frame)
      .add_int("width", s.width)
      .add_int("height", s.height)
      .add_int("spp", s.spp)
      .add_int("max_depth", s.max_depth)
      .add_uint("seed", s.seed)
      .add_int("threads", s.threads)
      .add_number("load_s", s.load_s)
      .add_number("build_s", s.build_s)
      .add_number("set_frame_s", s.set_frame_s)
      .add_number("trace_s", s.trace.trace_s)
      .add_number("write_s", s.write_s)
      .add_number("total_s", s.total_s)
      .add_uint("samples", s.trace.samples)
      .add_uint("camera_rays", s.trace.camera_rays)
      .add_uint("extension_rays", s.trace.extension_rays)
      .add_uint("shadow_rays", s.trace.shadow_rays)
      .add_uint("rays", s.trace.rays())
      .add_number("rays_per_s", s.trace.rays_per_s())
      .add_uint("nonfinite_samples", s.trace.nonfinite_samples)
      .add_uint("nonfinite_pixels", s.trace.nonfinite_pixels)
      .add_int("first_nonfinite_x", s.trace.first_nonfinite_x)
      .add_int("first_nonfinite_y", s.trace.first_nonfinite_y)
      .add_string("exr", s.exr)
      .add_string("png", s.png)
      .add_string("spp_png", s.spp_png);
  if (s.mode == "selective") {
    j.add_number("snapshot_s", s.snapshot_s)
        .add_number("saliency_s", s.saliency_s)
        .add_number("allocation_s", s.allocation_s)
        .add_int("min_spp", s.min_spp)
        .add_int("max_spp", s.max_spp)
        .add_number("mean_spp", s.mean_spp)
        .add_number("samples_saved", s.samples_saved)
        .add_uint("fixed_pixels", s.fixed_pixels)
        .add_string("map", s.map_source)
        .add_string("channels", s.channels)
        .add_uint("lights_used", s.lights_used)
        .add_uint("shadow_maps", s.shadow_maps)
        .add_uint("environment_maps", s.environment_maps)
        .add_string("motion_pass", s.motion_pass ? "yes" : "no")
        .add_bool("adaptive", s.adaptive);
    if (s.adaptive)
      j.add_number("pilot_mean_spp", s.pilot_mean_spp)
          .add_number("pilot_s", s.pilot_s)
          .add_number("estimate_s", s.estimate_s)
          .add_number("noise_dispersion", s.noise_dispersion)
          .add_number("noise_local_trust", s.noise_local_trust)
          .add_string("top_up_map", s.top_up_map);
  }
  j.add_bool("denoised", s.denoised).add_bool("aovs", s.aovs);
  if (s.denoised)
    j.add_string("denoiser", s.denoiser)
        .add_number("denoise_s", s.denoise_s)
        .add_int("denoise_passes", s.denoise_passes)
        .add_number("denoise_sigma_luminance", s.denoise_sigma_luminance)
        .add_number("denoise_sigma_normal", s.denoise_sigma_normal)
        .add_number("denoise_sigma_depth", s.denoise_sigma_depth)
        .add_number("denoise_saliency_strength", s.denoise_saliency_strength)
        .add_uint("denoise_outliers", s.denoise_outliers)
        .add_string("noisy_exr", s.noisy_exr);
  return j.str();
}

void write_text_file_atomic(const std::string& path, std::string_view text) {
  const fs::path target(path);
  const fs::path temp(temporary_path_for(path));  // the image writers' naming
  const InFlightTemporary in_flight(temp.string());
  const auto fail = [&](const std::string& reason) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw IoError("cannot write \"" + path + "\": " + reason);
  };

  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    // Nothing was created, but the message must name the target, not the temporary.
    throw IoError("cannot write \"" + path + "\": " + std::strerror(errno));
  }
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      fail(std::strerror(err));
    }
    done += size_t(n);
  }
  if (::close(fd) != 0) fail(std::strerror(errno));
  commit_temporary(temp.string(), path);
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace sel::app
