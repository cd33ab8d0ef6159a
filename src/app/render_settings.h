// What a rendered frame was made with, as its stats.json records it ("settings": "key=value;
// key=value; ...") and render --resume compares it: a frame counts as complete only when it was
// rendered from the same scene content (core/scene_hash.h, this frame's view included) with the
// same size, sampling, seed, depth, saliency model, map and denoising. Threads and timing are
// not settings: they do not change the image.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sel::app {

class RenderSettings {
 public:
  // Keys are unique and appear in the order added; values hold no "; ".
  RenderSettings& add(std::string key, std::string value);
  std::string str() const;  // "key=value; key=value"
  // The inverse of str(); nullopt for text that is not one.
  static std::optional<RenderSettings> parse(std::string_view text);
  const std::string* find(std::string_view key) const;
  const std::vector<std::pair<std::string, std::string>>& items() const { return items_; }

  // "width 320, now 160; aovs yes, now no", the recorded (this) against `now`; "" when equal.
  std::string differences(const RenderSettings& now) const;

 private:
  std::vector<std::pair<std::string, std::string>> items_;
};

// The settings a frame's stats.json holds, or nullopt (with *why set) when the file cannot be
// read, is not JSON or holds none (written by an older selective). *files (when given) gets its
// "files" record ("" when it has none).
std::optional<RenderSettings> recorded_settings(const std::string& stats_json, std::string* why,
                                                std::string* files = nullptr);

// What the stats file records of the frame's other files, read back from disk once written:
// "a.0003.exr=40123:0123456789abcdef; ..." (name, size in bytes, FNV-1a 64 of the bytes).
std::string files_record(const std::vector<std::string>& paths);
// "" when every file in `folder` is as `record` says; otherwise what differs, e.g.
// "a.0003.exr is 49152 bytes, recorded 50211" (a file cut short, replaced by another run's, or
// gone). An empty record (an older selective's stats) checks nothing.
std::string check_files(const std::string& record, const std::string& folder);

}  // namespace sel::app
