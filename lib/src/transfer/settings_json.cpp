#include "stylefill/transfer/settings_json.hpp"

#include <cmath>
#include <cstdint>
#include <set>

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

template <class E>
Result<E> enum_value(const json& j, const std::string& key, const std::string& source,
                     std::initializer_list<std::pair<const char*, E>> values) {
  std::string known;
  if (j.is_string())
    for (const auto& [name, v] : values)
      if (j.get<std::string>() == name) return v;
  for (const auto& [name, v] : values) known += std::string(known.empty() ? "" : ", ") + name;
  return bad(source, key, "must be one of " + known);
}

}  // namespace

Result<TransferSettings> settings_from_json(const json& j, const std::string& source, TransferSettings s) {
  if (!j.is_object()) return make_error(ErrorCode::validation, "a transfer config must be a JSON object", source);
  static const std::set<std::string> known = {"method", "dc_policy", "s_over_ac", "window_seconds", "k_neighbours",
                                              "pairing", "window_selection", "window_blend_width", "selection", "blend_width", "delta_smoothing_seconds", "ac_policy", "ratio_prior", "lambda_s", "lambda_b_ratio",
                                              "phase_term", "foot_cleanup", "feet", "segments", "segment_crossfade_seconds", "power_include_dc", "up_axis",
                                              "$schema"};
  for (const auto& [key, value] : j.items())
    if (!known.count(key)) return bad(source, key, "unknown key");
  if (j.contains("$schema") && !j["$schema"].is_string()) return bad(source, "$schema", "must be a string");
  if (j.contains("method")) {
    SF_ASSIGN(s.method, enum_value<Method>(j["method"], "method", source,
                                           {{"core", Method::core}, {"windowed", Method::windowed}, {"generalized", Method::generalized},
                                            {"segmented", Method::segmented}}));
  }
  if (j.contains("dc_policy")) {
    SF_ASSIGN(s.dc, enum_value<DcPolicy>(j["dc_policy"], "dc_policy", source,
                                         {{"signed_mean", DcPolicy::signed_mean}, {"magnitude", DcPolicy::magnitude}, {"keep", DcPolicy::keep}}));
  }
  if (j.contains("pairing")) {
    SF_ASSIGN(s.pairing, enum_value<Pairing>(j["pairing"], "pairing", source, {{"dtw", Pairing::dtw}, {"nearest", Pairing::nearest}}));
  }
  if (j.contains("window_selection")) {
    SF_ASSIGN(s.window_selection, enum_value<WindowSelection>(j["window_selection"], "window_selection", source,
                                                              {{"nearest", WindowSelection::nearest},
                                                               {"blend", WindowSelection::blend}}));
  }
  if (j.contains("window_blend_width")) {
    SF_ASSIGN(s.window_blend_width, number(j["window_blend_width"], "window_blend_width", source, 1e-3, 1e3));
  }
  if (j.contains("selection")) {
    SF_ASSIGN(s.selection, enum_value<SourceSelection>(j["selection"], "selection", source,
                                                       {{"power", SourceSelection::power},
                                                        {"blend", SourceSelection::blend}}));
  }

  if (j.contains("phase_term")) {
    SF_ASSIGN(s.phase_term, enum_value<PhaseTerm>(j["phase_term"], "phase_term", source,
                                                  {{"style_change", PhaseTerm::style_change}, {"paper", PhaseTerm::paper}}));
  }
  if (j.contains("ac_policy")) {
    SF_ASSIGN(s.ac, enum_value<AcPolicy>(j["ac_policy"], "ac_policy", source,
                                         {{"eq5", AcPolicy::eq5}, {"eq5_then_ratio", AcPolicy::eq5_then_ratio}, {"ratio", AcPolicy::ratio}}));
  }
  for (const char* key : {"s_over_ac", "foot_cleanup", "power_include_dc"})
    if (j.contains(key) && !j[key].is_boolean()) return bad(source, key, "must be true or false");
  if (j.contains("s_over_ac")) s.s_over_ac = j["s_over_ac"].get<bool>();
  if (j.contains("foot_cleanup")) s.foot_cleanup = j["foot_cleanup"].get<bool>();
  if (j.contains("ratio_prior")) { SF_ASSIGN(s.ratio_prior, number(j["ratio_prior"], "ratio_prior", source, 0, 1e3)); }
  if (j.contains("blend_width")) { SF_ASSIGN(s.blend_width, number(j["blend_width"], "blend_width", source, 1e-3, 1e3)); }
  if (j.contains("power_include_dc")) s.power.include_dc = j["power_include_dc"].get<bool>();
  if (j.contains("window_seconds")) {
    const json& w = j["window_seconds"];
    if (!w.is_array() || w.empty() || w.size() > 16) return bad(source, "window_seconds", "must be a list of 1 to 16 numbers");
    s.window_seconds.clear();
    for (const auto& v : w) {
      SF_ASSIGN(double sec, number(v, "window_seconds", source, 1e-3, 60.0));
      s.window_seconds.push_back(sec);
    }
  }
  if (j.contains("k_neighbours")) { SF_ASSIGN(s.k_neighbours, whole_number(j["k_neighbours"], "k_neighbours", source, 1, 64)); }
  if (j.contains("delta_smoothing_seconds")) {
    SF_ASSIGN(s.delta_smoothing_seconds, number(j["delta_smoothing_seconds"], "delta_smoothing_seconds", source, 0, 60));
  }
  if (j.contains("lambda_s")) { SF_ASSIGN(s.lambda_s, number(j["lambda_s"], "lambda_s", source, 0, 1e6)); }
  if (j.contains("lambda_b_ratio")) { SF_ASSIGN(s.lambda_b_ratio, number(j["lambda_b_ratio"], "lambda_b_ratio", source, 0, 1e6)); }
  if (j.contains("up_axis")) {
    SF_ASSIGN(s.motion.up_axis, whole_number(j["up_axis"], "up_axis", source, 0, 2));
    s.feet.up_axis = s.motion.up_axis;
  }
  if (j.contains("segment_crossfade_seconds")) {
    SF_ASSIGN(s.segment_crossfade_seconds, number(j["segment_crossfade_seconds"], "segment_crossfade_seconds", source, 0, 60));
  }

  if (j.contains("segments")) {
    const json& g = j["segments"];
    if (!g.is_object()) return bad(source, "segments", "must be an object");
    static const std::set<std::string> gk = {"threshold", "min_seconds", "max_segments", "speed_seconds", "use_speed", "fixed_seconds"};
    for (const auto& [key, value] : g.items())
      if (!gk.count(key)) return bad(source, "segments." + key, "unknown key");
    motion::SegmentSettings& seg = s.segments;
    if (g.contains("threshold")) { SF_ASSIGN(seg.threshold, number(g["threshold"], "segments.threshold", source, 0, 1)); }
    if (g.contains("min_seconds")) { SF_ASSIGN(seg.min_seconds, number(g["min_seconds"], "segments.min_seconds", source, 0, 3600)); }
    if (g.contains("max_segments")) { SF_ASSIGN(seg.max_segments, whole_number(g["max_segments"], "segments.max_segments", source, 1, 1000)); }
    if (g.contains("speed_seconds")) { SF_ASSIGN(seg.speed_seconds, number(g["speed_seconds"], "segments.speed_seconds", source, 0, 60)); }
    if (g.contains("fixed_seconds")) { SF_ASSIGN(seg.fixed_seconds, number(g["fixed_seconds"], "segments.fixed_seconds", source, 0, 3600)); }
    if (g.contains("use_speed")) {
      if (!g["use_speed"].is_boolean()) return bad(source, "segments.use_speed", "must be true or false");
      seg.use_speed = g["use_speed"].get<bool>();
    }
  }
  if (j.contains("feet")) {
    const json& f = j["feet"];
    if (!f.is_object()) return bad(source, "feet", "must be an object");
    static const std::set<std::string> fk = {"foot_joints", "height_threshold", "speed_threshold", "min_contact_frames", "blend_frames",
                                           "reach_smoothing_seconds", "lift_out_of_reach", "soft_reach"};
    for (const auto& [key, value] : f.items())
      if (!fk.count(key)) return bad(source, "feet." + key, "unknown key");
    if (f.contains("foot_joints")) {
      if (!f["foot_joints"].is_array()) return bad(source, "feet.foot_joints", "must be a list of joint names");
      s.feet.foot_joints.clear();
      for (const auto& v : f["foot_joints"]) {
        if (!v.is_string()) return bad(source, "feet.foot_joints", "must be a list of joint names");
        s.feet.foot_joints.push_back(v.get<std::string>());
      }
    }
    if (f.contains("height_threshold")) { SF_ASSIGN(s.feet.height_threshold, number(f["height_threshold"], "feet.height_threshold", source, 0, 1)); }
    if (f.contains("speed_threshold")) { SF_ASSIGN(s.feet.speed_threshold, number(f["speed_threshold"], "feet.speed_threshold", source, 0, 10)); }
    if (f.contains("min_contact_frames")) {
      SF_ASSIGN(s.feet.min_contact_frames, whole_number(f["min_contact_frames"], "feet.min_contact_frames", source, 0, 1000));
    }
    if (f.contains("blend_frames")) {
      SF_ASSIGN(s.feet.blend_frames, whole_number(f["blend_frames"], "feet.blend_frames", source, 0, 1000));
    }
    if (f.contains("lift_out_of_reach")) {
      if (!f["lift_out_of_reach"].is_boolean()) return bad(source, "feet.lift_out_of_reach", "must be true or false");
      s.feet.lift_out_of_reach = f["lift_out_of_reach"].get<bool>();
    }
    if (f.contains("soft_reach")) { SF_ASSIGN(s.feet.soft_reach, number(f["soft_reach"], "feet.soft_reach", source, 0, 0.5)); }
    if (f.contains("reach_smoothing_seconds")) {
      SF_ASSIGN(s.feet.reach_smoothing_seconds, number(f["reach_smoothing_seconds"], "feet.reach_smoothing_seconds", source, 0, 2));
    }
  }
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

json to_json(const TransferSettings& s) {
  return {
      {"method", to_string(s.method)},
      {"dc_policy", to_string(s.dc)},
      {"s_over_ac", s.s_over_ac},
      {"window_seconds", s.window_seconds},
      {"k_neighbours", s.k_neighbours},
      {"pairing", to_string(s.pairing)},
      {"window_selection", to_string(s.window_selection)},
      {"window_blend_width", s.window_blend_width},
      {"selection", to_string(s.selection)},
      {"blend_width", s.blend_width},
      {"delta_smoothing_seconds", s.delta_smoothing_seconds},
      {"ac_policy", to_string(s.ac)},
      {"ratio_prior", s.ratio_prior},
      {"lambda_s", s.lambda_s},
      {"lambda_b_ratio", s.lambda_b_ratio},
      {"phase_term", to_string(s.phase_term)},
      {"foot_cleanup", s.foot_cleanup},
      {"segments",
       {{"threshold", s.segments.threshold},
        {"min_seconds", s.segments.min_seconds},
        {"max_segments", s.segments.max_segments},
        {"speed_seconds", s.segments.speed_seconds},
        {"use_speed", s.segments.use_speed},
        {"fixed_seconds", s.segments.fixed_seconds}}},
      {"segment_crossfade_seconds", s.segment_crossfade_seconds},
      {"power_include_dc", s.power.include_dc},
      {"up_axis", s.motion.up_axis},
      {"feet",
       {{"foot_joints", s.feet.foot_joints},
        {"height_threshold", s.feet.height_threshold},
        {"speed_threshold", s.feet.speed_threshold},
        {"min_contact_frames", s.feet.min_contact_frames},
        {"blend_frames", s.feet.blend_frames},
        {"reach_smoothing_seconds", s.feet.reach_smoothing_seconds},
        {"lift_out_of_reach", s.feet.lift_out_of_reach},
        {"soft_reach", s.feet.soft_reach}}},
  };
}

}  // namespace stylefill::transfer
