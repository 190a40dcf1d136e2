#include "fpr/io/metrics_json.h"

#include <array>

#include "fpr/common/config.h"

namespace fpr::io {

namespace {

const char* KindName(JsonKind k) {
  switch (k) {
    case JsonKind::kString:
      return "a string";
    case JsonKind::kBool:
      return "true or false";
    case JsonKind::kNumber:
      return "a number";
    case JsonKind::kObject:
      return "an object";
    case JsonKind::kArray:
      return "an array";
    case JsonKind::kStringArray:
      return "an array of strings";
  }
  return "?";
}

bool Holds(const nlohmann::json& v, JsonKind k) {
  switch (k) {
    case JsonKind::kString:
      return v.is_string();
    case JsonKind::kBool:
      return v.is_boolean();
    case JsonKind::kNumber:
      return v.is_number() || v.is_null();
    case JsonKind::kObject:
      return v.is_object();
    case JsonKind::kArray:
      return v.is_array();
    case JsonKind::kStringArray:
      if (!v.is_array()) return false;
      for (const nlohmann::json& e : v) {
        if (!e.is_string()) return false;
      }
      return true;
  }
  return false;
}

// What the value is, for the message: its kind, and a short quote of it.
std::string Describe(const nlohmann::json& v) {
  std::string text = v.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return std::string(v.type_name()) + " (" + text + ")";
}

// `path` is nlohmann's JSON pointer (RFC 6901: it escapes ~ and / in keys).
void Walk(const nlohmann::json& j, const nlohmann::json::json_pointer& path, const std::string& file,
          const std::function<std::optional<JsonKind>(std::string_view)>& kind_of) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const nlohmann::json::json_pointer at = path / it.key();
      if (const std::optional<JsonKind> k = kind_of(it.key()); k && !Holds(it.value(), *k)) {
        throw ConfigError(file + ": key '" + at.to_string() + "' must be " + KindName(*k) + ", not " +
                          Describe(it.value()));
      }
      Walk(it.value(), at, file, kind_of);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) Walk(j[i], path / i, file, kind_of);
  }
}

bool EndsWith(std::string_view s, std::string_view tail) {
  return s.size() >= tail.size() && s.substr(s.size() - tail.size()) == tail;
}

}  // namespace

void CheckJsonKinds(const nlohmann::json& j, const std::string& file,
                    const std::function<std::optional<JsonKind>(std::string_view key)>& kind_of) {
  Walk(j, nlohmann::json::json_pointer(), file, kind_of);
}

std::optional<JsonKind> MetricsKeyKind(std::string_view key) {
  if (key == "scenario" || key == "controller" || key == "estimation") return JsonKind::kString;
  if (key == "crashed" || key == "success") return JsonKind::kBool;
  if (key == "drones") return JsonKind::kArray;
  if (key == "relative_pose_raw" || key == "relative_pose_filtered" || key == "attitude_tracking") {
    return JsonKind::kObject;
  }
  if (key == "seed" || key == "drone" || key == "samples") return JsonKind::kNumber;
  static constexpr std::array<std::string_view, 8> kNumberTails = {"_m",    "_deg",    "_n",     "_s",
                                                                   "_rate", "_factor", "_steps", "_fraction"};
  for (std::string_view tail : kNumberTails) {
    if (EndsWith(key, tail)) return JsonKind::kNumber;
  }
  return std::nullopt;
}

}  // namespace fpr::io
