#include "stylefill/transfer/settings.hpp"

#include <nlohmann/json.hpp>

namespace stylefill::transfer {

namespace {

using nlohmann::json;

// get and set of a member reached by `field` from a TransferSettings `s`.
#define SF_SETTING(field)                                           \
  .get = [](const TransferSettings& s) { return json(s.field); }, \
  .set = [](TransferSettings& s, const json& v) { v.get_to(s.field); }
// The same for an enum member, as its index in `choices`.
#define SF_CHOICE(field, E)                                                           \
  .get = [](const TransferSettings& s) { return json(static_cast<int>(s.field)); }, \
  .set = [](TransferSettings& s, const json& v) { s.field = static_cast<E>(v.get<int>()); }

std::vector<SettingSpec> make_table() {
  using T = SettingType;
  return {
      {.key = "method", .type = T::choice, .choices = {"core", "windowed", "generalized", "segmented"}, .database = true,
       .description = "Eq. 5 on whole clips, Eq. 5 in sliding windows, Eq. 8, or core on each segment between the clip's change points.",
       SF_CHOICE(method, Method)},
      {.key = "dc_policy", .type = T::choice, .choices = {"signed_mean", "magnitude", "keep"}, .alias = "dc",
       .description = "How the mean posture (DC) is transferred.", SF_CHOICE(dc, DcPolicy)},
      {.key = "s_over_ac", .type = T::boolean, .alias = "sall",
       .description = "s = R / max over AC bins (true) or over all bins as printed (false).", SF_SETTING(s_over_ac)},
      {.key = "window_seconds", .type = T::numbers, .lo = 1e-3, .hi = 60, .max_items = 16, .alias = "win", .preset = "paper",
       .preset_value = paper_window_seconds, .database = true, SF_SETTING(window_seconds)},
      {.key = "k_neighbours", .type = T::integer, .lo = 1, .hi = 64, .alias = "k",
       .description = "window_selection nearest: reference windows blended per target window (a windowed job with "
                      "window_selection blend refuses a value other than 1).",
       SF_SETTING(k_neighbours)},
      {.key = "delta_smoothing_seconds", .type = T::number, .lo = 0, .hi = 60, .alias = "ds",
       .description = "windowed and generalized: sigma in seconds of a Gaussian over time applied to every frame's blended "
                      "style difference before Eq. 5, and for generalized to Eq. 8's phase targets (0: per frame, the paper).",
       SF_SETTING(delta_smoothing_seconds)},
      {.key = "pairing", .type = T::choice, .choices = {"dtw", "nearest"}, .alias = "pair", .database = true,
       SF_CHOICE(pairing, Pairing)},
      {.key = "window_selection", .type = T::choice, .choices = {"nearest", "blend"}, .alias = "wsel",
       .description = "windowed and generalized: the style difference of a target window from its k nearest neutral windows "
                      "(the paper), or from every pair's nearest window weighted by a Gaussian kernel on their "
                      "skeletal-power distances, the posture change from the pairs' whole clips, direction-averaged (as "
                      "core's blend; the default).",
       SF_CHOICE(window_selection, WindowSelection)},
      {.key = "window_blend_width", .type = T::number, .lo = 1e-3, .hi = 1e3, .alias = "wbw",
       .description = "window_selection blend: kernel width as a multiple of the median of the pairs' nearest-window distances.",
       SF_SETTING(window_blend_width)},
      {.key = "selection", .type = T::choice, .choices = {"power", "blend"}, .alias = "sel",
       .description = "How the core method picks the source action: the nearest pair in skeletal power, or a kernel-weighted "
                      "blend of every pair.",
       SF_CHOICE(selection, SourceSelection)},
      {.key = "blend_width", .type = T::number, .lo = 1e-3, .hi = 1e3, .alias = "bw",
       .description = "selection blend: kernel width as a multiple of the median skeletal-power distance.",
       SF_SETTING(blend_width)},
      {.key = "ac_policy", .type = T::choice, .choices = {"eq5", "eq5_then_ratio", "ratio"}, .alias = "ac",
       .description = "core: the AC change: Eq. 5, Eq. 5 then the styled/neutral amplitude ratio, or the ratio alone.",
       SF_CHOICE(ac, AcPolicy)},
      {.key = "ratio_prior", .type = T::number, .lo = 0, .hi = 1e3, .alias = "rp",
       .description = "core: pulls the amplitude ratio of barely moving DOFs toward 1 (multiple of the median DOF power).",
       SF_SETTING(ratio_prior)},
      {.key = "lambda_s", .type = T::number, .lo = 0, .hi = 1e6, SF_SETTING(lambda_s)},
      {.key = "lambda_b_ratio", .type = T::number, .lo = 0, .hi = 1e6, SF_SETTING(lambda_b_ratio)},
      {.key = "phase_term", .type = T::choice, .choices = {"style_change", "paper"}, .alias = "phase",
       SF_CHOICE(phase_term, PhaseTerm)},
      {.key = "segments.threshold", .type = T::number, .lo = 0, .hi = 1, .alias = "segth",
       .description = "share of the whole clip's variance a split must explain, the mean of the pose's and the speed's "
                      "shares (1: never split).",
       SF_SETTING(segments.threshold)},
      {.key = "segments.min_seconds", .type = T::number, .lo = 0, .hi = 3600, .alias = "segmin",
       SF_SETTING(segments.min_seconds)},
      {.key = "segments.max_segments", .type = T::integer, .lo = 1, .hi = 1000, SF_SETTING(segments.max_segments)},
      {.key = "segments.speed_seconds", .type = T::number, .lo = 0, .hi = 60, SF_SETTING(segments.speed_seconds)},
      {.key = "segments.use_speed", .type = T::boolean, .alias = "segpose", SF_SETTING(segments.use_speed)},
      {.key = "segments.fixed_seconds", .type = T::number, .lo = 0, .hi = 3600, .alias = "segfix",
       .description = "> 0: cut every fixed_seconds instead of detecting change points.", SF_SETTING(segments.fixed_seconds)},
      {.key = "segment_crossfade_seconds", .type = T::number, .lo = 0, .hi = 60, .alias = "segx",
       .description = "segmented: seconds over which one segment's change gives way to the next's, centred on the cut.",
       SF_SETTING(segment_crossfade_seconds)},
      {.key = "foot_cleanup", .type = T::boolean, .alias = "nofoot", SF_SETTING(foot_cleanup)},
      {.key = "feet.foot_joints", .type = T::names, SF_SETTING(feet.foot_joints)},
      {.key = "feet.height_threshold", .type = T::number, .lo = 0, .hi = 1, SF_SETTING(feet.height_threshold)},
      {.key = "feet.speed_threshold", .type = T::number, .lo = 0, .hi = 10, SF_SETTING(feet.speed_threshold)},
      {.key = "feet.min_contact_frames", .type = T::integer, .lo = 0, .hi = 1000, SF_SETTING(feet.min_contact_frames)},
      {.key = "feet.blend_frames", .type = T::integer, .lo = 0, .hi = 1000, .alias = "bf", SF_SETTING(feet.blend_frames)},
      {.key = "feet.soft_reach", .type = T::number, .lo = 0, .hi = 0.5, .alias = "sr", SF_SETTING(feet.soft_reach)},
      {.key = "feet.reach_smoothing_seconds", .type = T::number, .lo = 0, .hi = 2, SF_SETTING(feet.reach_smoothing_seconds)},
      {.key = "feet.lift_out_of_reach", .type = T::boolean, .alias = "nolift", SF_SETTING(feet.lift_out_of_reach)},
      {.key = "power_include_dc", .type = T::boolean, .database = true, SF_SETTING(power.include_dc)},
      // The vertical axis of both the DOFs' decomposition and the foot cleanup.
      {.key = "up_axis", .type = T::integer, .lo = 0, .hi = 2,
       .get = [](const TransferSettings& s) { return json(s.motion.up_axis); },
       .set = [](TransferSettings& s, const json& v) { s.feet.up_axis = s.motion.up_axis = v.get<int>(); }},
  };
}

#undef SF_SETTING
#undef SF_CHOICE

// The spelling of an enum value: its index in the choices of the setting `key`.
std::string spelling(std::string_view key, int index) {
  const SettingSpec* spec = find_setting(key);
  return spec && index >= 0 && index < static_cast<int>(spec->choices.size()) ? std::string(spec->choices[index]) : "?";
}

}  // namespace

const std::vector<SettingSpec>& setting_table() {
  static const std::vector<SettingSpec> table = make_table();
  return table;
}

const SettingSpec* find_setting(std::string_view key) {
  for (const SettingSpec& s : setting_table())
    if (s.key == key) return &s;
  return nullptr;
}

const SettingSpec* find_setting_alias(std::string_view alias) {
  for (const SettingSpec& s : setting_table())
    if (!s.alias.empty() && s.alias == alias) return &s;
  return nullptr;
}

std::vector<double> paper_window_seconds() { return {17.0 / 120.0, 19.0 / 120.0, 21.0 / 120.0}; }

bool uses_windows(Method m) { return m == Method::windowed || m == Method::generalized; }

std::string to_string(Method m) { return spelling("method", static_cast<int>(m)); }
std::string to_string(DcPolicy p) { return spelling("dc_policy", static_cast<int>(p)); }
std::string to_string(PhaseTerm p) { return spelling("phase_term", static_cast<int>(p)); }
std::string to_string(Pairing p) { return spelling("pairing", static_cast<int>(p)); }
std::string to_string(SourceSelection s) { return spelling("selection", static_cast<int>(s)); }
std::string to_string(AcPolicy p) { return spelling("ac_policy", static_cast<int>(p)); }
std::string to_string(WindowSelection w) { return spelling("window_selection", static_cast<int>(w)); }

Result<Method> parse_method(const std::string& s) {
  const SettingSpec& spec = *find_setting("method");
  for (std::size_t i = 0; i < spec.choices.size(); ++i)
    if (spec.choices[i] == s) return static_cast<Method>(i);
  std::string expected;
  for (std::size_t i = 0; i < spec.choices.size(); ++i)
    expected += (i == 0 ? "" : i + 1 == spec.choices.size() ? " or " : ", ") + std::string(spec.choices[i]);
  return make_error(ErrorCode::usage, "unknown method '" + s + "' (expected " + expected + ")");
}

}  // namespace stylefill::transfer
