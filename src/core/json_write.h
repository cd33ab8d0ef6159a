// Writing JSON: string and number literals that read back exactly, and a flat object builder,
// keys in insertion order, one per line (the stats files, the farm's summary, the bench and the
// experiment's manifests). Reading is core/json.h's.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace sel::json {

// A JSON string literal (with the quotes). Control characters are escaped, and bytes that are
// not valid UTF-8 (possible in file names) become U+FFFD so the file stays valid JSON.
std::string json_string(std::string_view s);
// Shortest text that reads back as the same double; null for NaN and infinities (JSON has none).
std::string json_number(double v);

// Builds one JSON object, keys in insertion order, one per line.
class JsonObject {
 public:
  JsonObject& add_string(std::string_view key, std::string_view value);
  JsonObject& add_int(std::string_view key, int64_t value);
  JsonObject& add_uint(std::string_view key, uint64_t value);
  JsonObject& add_number(std::string_view key, double value);
  JsonObject& add_bool(std::string_view key, bool value);
  std::string str() const;  // ends with a newline

 private:
  JsonObject& add_raw(std::string_view key, std::string value);
  std::string body_;
};

}  // namespace sel::json
