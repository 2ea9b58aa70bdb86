#include "stylefill/transfer/settings_json.hpp"

#include <cmath>
#include <cstdint>

#include "stylefill/base/fs.hpp"

namespace stylefill::transfer {

namespace {

using nlohmann::json;

Error bad(const std::string& source, const std::string& key, const std::string& why) {
  return make_error(ErrorCode::validation, "config key '" + key + "': " + why, source);
}

Result<double> number(const json& j, const std::string& key, const std::string& source, double lo, double hi) {
  if (!j.is_number()) return bad(source, key, "must be a number");
  const double v = j.get<double>();
  if (!(v >= lo && v <= hi)) return bad(source, key, "must be between " + std::to_string(lo) + " and " + std::to_string(hi));
  return v;
}

// A JSON integer within [lo, hi]. Range-checked before narrowing: get<int>() would
// wrap 4294967299 to 3 and accept it. A number with a zero fraction (3.0) is a whole
// number, as JSON Schema's "integer" says (the schema and this loader agree).
Result<int> whole_number(const json& j, const std::string& key, const std::string& source, int lo, int hi) {
  const std::string why = "must be a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (!(v >= lo && v <= hi) || v != std::floor(v)) return bad(source, key, why);
    return static_cast<int>(v);
  }
  if (!j.is_number_integer()) return bad(source, key, why);
  const bool too_big = j.is_number_unsigned() ? j.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)
                                              : j.get<std::int64_t>() > hi;
  if (too_big || j.get<std::int64_t>() < lo) return bad(source, key, why);
  return static_cast<int>(j.get<std::int64_t>());
}

// A list of numbers, each in [lo, hi], 1 to max_items of them.
Result<json> number_list(const json& j, const SettingSpec& spec, const std::string& key, const std::string& source) {
  if (!j.is_array() || j.empty() || j.size() > static_cast<std::size_t>(spec.max_items))
    return bad(source, key, "must be a list of 1 to " + std::to_string(spec.max_items) + " numbers");
  json out = json::array();
  for (const auto& v : j) {
    SF_ASSIGN(const double x, number(v, key, source, spec.lo, spec.hi));
    out.push_back(x);
  }
  return out;
}

Result<json> name_list(const json& j, const std::string& key, const std::string& source) {
  if (!j.is_array()) return bad(source, key, "must be a list of names");
  for (const auto& v : j)
    if (!v.is_string()) return bad(source, key, "must be a list of names");
  return j;
}

// `j` checked against the setting's type and bounds: the value its `set` takes.
Result<json> checked(const SettingSpec& spec, const json& j, const std::string& source) {
  const std::string key(spec.key);
  switch (spec.type) {
    case SettingType::number: {
      SF_ASSIGN(const double v, number(j, key, source, spec.lo, spec.hi));
      return json(v);
    }
    case SettingType::integer: {
      SF_ASSIGN(const int v, whole_number(j, key, source, static_cast<int>(spec.lo), static_cast<int>(spec.hi)));
      return json(v);
    }
    case SettingType::boolean:
      if (!j.is_boolean()) return bad(source, key, "must be true or false");
      return j;
    case SettingType::choice: {
      for (std::size_t i = 0; i < spec.choices.size(); ++i)
        if (j.is_string() && j.get<std::string>() == spec.choices[i]) return json(static_cast<int>(i));
      std::string known;
      for (std::string_view c : spec.choices) known += (known.empty() ? "" : ", ") + std::string(c);
      return bad(source, key, "must be one of " + known);
    }
    case SettingType::numbers: return number_list(j, spec, key, source);
    case SettingType::names: return name_list(j, key, source);
  }
  return bad(source, key, "has no type");
}

Status apply(const SettingSpec& spec, const json& j, const std::string& source, TransferSettings& s) {
  SF_ASSIGN(const json v, checked(spec, j, source));
  spec.set(s, v);
  return {};
}

// True for a key that holds an object of settings ("feet", "segments").
bool is_group(const std::string& key) {
  for (const SettingSpec& spec : setting_table())
    if (spec.key.size() > key.size() && spec.key.starts_with(key) && spec.key[key.size()] == '.') return true;
  return false;
}

// A bound as JSON: a whole number as an integer, so the schema reads 60 rather than 60.0.
json bound(double v) { return v == std::floor(v) && std::abs(v) < 1e15 ? json(static_cast<std::int64_t>(v)) : json(v); }

json schema_of(const SettingSpec& spec) {
  json p;
  switch (spec.type) {
    case SettingType::number: p = {{"type", "number"}, {"minimum", bound(spec.lo)}, {"maximum", bound(spec.hi)}}; break;
    case SettingType::integer: p = {{"type", "integer"}, {"minimum", bound(spec.lo)}, {"maximum", bound(spec.hi)}}; break;
    case SettingType::boolean: p = {{"type", "boolean"}}; break;
    case SettingType::choice:
      p["enum"] = json::array();
      for (std::string_view c : spec.choices) p["enum"].push_back(std::string(c));
      break;
    case SettingType::numbers:
      p = {{"type", "array"},
           {"items", {{"type", "number"}, {"minimum", bound(spec.lo)}, {"maximum", bound(spec.hi)}}},
           {"minItems", 1},
           {"maxItems", spec.max_items}};
      break;
    case SettingType::names: p = {{"type", "array"}, {"items", {{"type", "string"}}}}; break;
  }
  if (!spec.description.empty()) p["description"] = std::string(spec.description);
  return p;
}

// The groups' own descriptions in the schema.
const std::pair<const char*, const char*> kGroupDescriptions[] = {
    {"segments", "segmented: where the target is cut (motion/segments.hpp)."},
};

// Every key of `j` is a setting, a group of them or "$schema", and every group's keys are
// its settings; the first stranger is the error, before any value is read.
Status check_keys(const json& j, const std::string& source) {
  for (const auto& [key, value] : j.items()) {
    if (key == "$schema" || is_group(key)) continue;
    const SettingSpec* spec = find_setting(key);
    if (!spec || spec->key.find('.') != std::string_view::npos) return bad(source, key, "unknown key");
  }
  if (j.contains("$schema") && !j["$schema"].is_string()) return bad(source, "$schema", "must be a string");
  for (const auto& [key, value] : j.items()) {
    if (!is_group(key)) continue;
    if (!value.is_object()) return bad(source, key, "must be an object");
    for (const auto& [sub, v] : value.items())
      if (!find_setting(key + "." + sub)) return bad(source, key + "." + sub, "unknown key");
  }
  return {};
}

}  // namespace

Result<TransferSettings> settings_from_json(const json& j, const std::string& source, TransferSettings s) {
  if (!j.is_object()) return make_error(ErrorCode::validation, "a transfer config must be a JSON object", source);
  SF_TRY(check_keys(j, source));
  // The values in table order, so a config with two bad values names the same one always.
  for (const SettingSpec& spec : setting_table())
    if (const json::json_pointer p = setting_pointer(spec); j.contains(p)) SF_TRY(apply(spec, j[p], source, s));
  return s;
}

Result<TransferSettings> settings_from_file(const std::string& path, TransferSettings base) {
  SF_ASSIGN(const std::string text, read_file(path, 1 << 20));
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    // nlohmann reports a byte offset; turn it into line and column.
    int line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    return make_error(ErrorCode::parse, std::string("invalid JSON: ") + e.what(), path, line, col);
  }
  return settings_from_json(j, path, std::move(base));
}

Result<TransferSettings> settings_from_options(const std::string& config_path, const std::string& method) {
  TransferSettings st;
  if (!config_path.empty()) {
    SF_ASSIGN(st, settings_from_file(config_path, st));
  }
  if (!method.empty()) {
    SF_ASSIGN(st.method, parse_method(method));
  }
  return st;
}

json::json_pointer setting_pointer(const SettingSpec& spec) {
  std::string p(1, '/');
  for (char c : spec.key) p.push_back(c == '.' ? '/' : c);
  return json::json_pointer(p);
}

json to_json(const TransferSettings& s) {
  json out = json::object();
  for (const SettingSpec& spec : setting_table()) {
    const json v = spec.get(s);
    out[setting_pointer(spec)] = spec.type == SettingType::choice ? json(std::string(spec.choices.at(v.get<int>()))) : v;
  }
  return out;
}

json config_schema() {
  json props = {{"$schema", {{"type", "string"}}}};
  for (const auto& [group, description] : kGroupDescriptions) props[group]["description"] = description;
  for (const SettingSpec& spec : setting_table()) {
    const std::size_t dot = spec.key.find('.');
    if (dot == std::string_view::npos) {
      props[std::string(spec.key)] = schema_of(spec);
      continue;
    }
    json& group = props[std::string(spec.key.substr(0, dot))];
    group["type"] = "object";
    group["additionalProperties"] = false;
    group["properties"][std::string(spec.key.substr(dot + 1))] = schema_of(spec);
  }
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"$id", "https://stylefill.invalid/schemas/transfer-config.schema.json"},
          {"title", "stylefill transfer settings (--config)"},
          {"description",
           "Every key is optional; missing keys keep the defaults documented in "
           "lib/include/stylefill/transfer/settings.hpp. Unknown keys are errors. Generated from "
           "transfer::setting_table() (tests/settings_table_test.cpp holds this file to it)."},
          {"type", "object"},
          {"additionalProperties", false},
          {"properties", props}};
}

}  // namespace stylefill::transfer
