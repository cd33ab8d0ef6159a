#include "app/render_settings.h"

#include <stdexcept>

#include "core/files.h"
#include "core/json.h"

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

std::optional<RenderSettings> recorded_settings(const std::string& stats_json, std::string* why) {
  try {
    const json::Value v = json::parse(read_text_file(stats_json));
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

}  // namespace sel::app
