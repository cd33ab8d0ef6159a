#include "app/render_settings.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/files.h"
#include "core/image_io.h"
#include "core/json.h"
#include "core/scene_hash.h"

namespace sel::app {

RenderSettings& RenderSettings::add(std::string key, std::string value) {
  for (auto& [k, v] : items_)
    if (k == key) throw std::logic_error("RenderSettings: key " + key + " added twice");
  items_.emplace_back(std::move(key), std::move(value));
  return *this;
}

std::string RenderSettings::str() const {
  std::string s;
  for (const auto& [k, v] : items_) s += (s.empty() ? "" : "; ") + k + "=" + v;
  return s;
}

std::optional<RenderSettings> RenderSettings::parse(std::string_view text) {
  RenderSettings r;
  while (!text.empty()) {
    const size_t end = text.find("; ");
    const std::string_view item = text.substr(0, end);
    const size_t eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0) return std::nullopt;
    const std::string key(item.substr(0, eq));
    if (r.find(key)) return std::nullopt;
    r.items_.emplace_back(key, std::string(item.substr(eq + 1)));
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 2);
  }
  return r;
}

const std::string* RenderSettings::find(std::string_view key) const {
  for (const auto& [k, v] : items_)
    if (k == key) return &v;
  return nullptr;
}

std::string RenderSettings::differences(const RenderSettings& now) const {
  std::string out;
  const auto say = [&](const std::string& key, const std::string* was, const std::string* is) {
    out += (out.empty() ? "" : "; ") + key + " " + (was ? *was : "(not recorded)") + ", now " +
           (is ? *is : "(none)");
  };
  for (const auto& [k, v] : items_) {
    const std::string* n = now.find(k);
    if (!n || *n != v) say(k, &v, n);
  }
  for (const auto& [k, v] : now.items_)
    if (!find(k)) say(k, nullptr, &v);
  return out;
}

std::optional<RenderSettings> recorded_settings(const std::string& stats_json, std::string* why,
                                                std::string* files) {
  try {
    const json::Value v = json::parse(read_text_file(stats_json));
    if (files) {
      const json::Value* f = v.is(json::Type::Object) ? v.find("files") : nullptr;
      *files = f && f->is(json::Type::String) ? f->string : "";
    }
    const json::Value* s = v.is(json::Type::Object) ? v.find("settings") : nullptr;
    if (!s || !s->is(json::Type::String)) {
      *why = "it records no settings (written by an older selective)";
      return std::nullopt;
    }
    std::optional<RenderSettings> r = RenderSettings::parse(s->string);
    if (!r) *why = "its settings cannot be read";
    return r;
  } catch (const std::exception& e) {
    *why = std::string("it cannot be read: ") + e.what();
    return std::nullopt;
  }
}

namespace {

// Size and hash of a file's bytes; false when it cannot be read.
bool file_digest(const std::string& path, uint64_t* size, uint64_t* hash) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  ContentHash h;
  char buf[1 << 16];
  uint64_t n = 0;
  while (in) {
    in.read(buf, sizeof buf);
    const std::streamsize got = in.gcount();
    if (got <= 0) break;
    h.bytes(buf, size_t(got));
    n += uint64_t(got);
  }
  if (in.bad()) return false;
  *size = n;
  *hash = h.digest();
  return true;
}

}  // namespace

std::string files_record(const std::vector<std::string>& paths) {
  RenderSettings r;
  for (const std::string& p : paths) {
    uint64_t size = 0, hash = 0;
    if (!file_digest(p, &size, &hash)) throw IoError("cannot read back \"" + p + "\"");
    r.add(std::filesystem::path(p).filename().string(),
          std::to_string(size) + ":" + hex64(hash));
  }
  return r.str();
}

std::string check_files(const std::string& record, const std::string& folder) {
  if (record.empty()) return {};
  const std::optional<RenderSettings> files = RenderSettings::parse(record);
  if (!files) return "its record of the frame's files cannot be read";
  std::string out;
  for (const auto& [name, value] : files->items()) {
    const std::string path = (folder.empty() ? "" : folder + "/") + name;
    uint64_t size = 0, hash = 0;
    std::string what;
    if (!file_digest(path, &size, &hash)) {
      what = name + " is missing";
    } else {
      const std::string was_size = value.substr(0, value.find(':'));
      if (std::to_string(size) != was_size)
        what = name + " is " + std::to_string(size) + " bytes, recorded " + was_size;
      else if (value.substr(value.find(':') + 1) != hex64(hash))
        what = name + " is not the file the frame wrote (another run's, or changed)";
    }
    if (!what.empty()) out += (out.empty() ? "" : "; ") + what;
  }
  return out;
}

}  // namespace sel::app
