#pragma once
// Every knob of the style transfer in one struct with its default and why. Loaded
// from JSON by transfer/settings_json.hpp (schemas/transfer-config.schema.json).

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "stylefill/base/result.hpp"
#include "stylefill/motion/motion.hpp"
#include "stylefill/motion/segments.hpp"
#include "stylefill/spectral/power.hpp"
#include "stylefill/transfer/foot_plants.hpp"

namespace stylefill::transfer {

enum class Method {
  core,         // Eq. 5 on whole clips (§3.1)
  windowed,     // Eq. 5 in sliding Hann windows around every frame (§3.2)
  generalized,  // Eq. 8: windowed plus smoothness and inter-joint phase terms (§3.3)
  segmented,    // core on each segment between the target's change points (motion/segments.hpp),
                // the segments' changes crossfaded; exactly core on a clip of one segment
};

// True for the methods that read the style database's window index (windowed, generalized).
bool uses_windows(Method m);

// How the mean posture (the DC bin) is transferred. A magnitude has no sign, so Eq. 5
// applied to DC can move a joint away from the style when the means have opposite
// signs; `signed_mean` adds the signed difference of the means instead.
enum class DcPolicy {
  signed_mean,  // mean' = mean + (mean^s − mean^r)                     (default)
  magnitude,    // Eq. 5 literally: R'[0] = R[0] + s[0]·(R^s[0] − R^r[0])
  keep,         // mean' = mean (style changes only the motion around the posture)
};

// Eq. 8's binary phase term: what the relative phase of DOFs i, j is pulled toward.
enum class PhaseTerm {
  style_change,  // (A_i − A_j) + ((A^s_i − A^s_j) − (A^r_i − A^r_j)): the style's change (default)
  paper,         // (A^s_i − A^s_j): the source's absolute relative phase, as printed
};

// How a styled window is paired with the neutral (reference) window it is compared to.
enum class Pairing {
  dtw,      // styled clip aligned to the neutral clip of its action offline (default)
  nearest,  // styled window nearest in skeletal power to the chosen reference window
};

// How the core method changes the motion around the posture (the AC bins).
enum class AcPolicy {
  eq5,            // R' = R + s·(R^s − R^r), Eq. 5 as printed (default)
  eq5_then_ratio, // Eq. 5, then × the amplitude ratio P^s/P^r per DOF: counts an amplitude
                  // change twice (additively and as a scale); it overshoots known operators
  ratio,          // R' = R · P^s/P^r per DOF: the style as a scale of each DOF's motion
};

// How the core method picks the (neutral, styled) pair to learn the style from.
enum class SourceSelection {
  power,      // the pair whose neutral clip is nearest in whole-clip skeletal power (Table 1)
  blend,      // every pair, weighted by a Gaussian kernel on skeletal-power distance;
              // the posture change is direction-averaged (transfer/style_delta.hpp)
};

// Windowed/generalized: which neutral windows a target window draws its style difference from.
enum class WindowSelection {
  nearest,  // the k_neighbours nearest windows of any pair, by inverse distance (paper: k = 1)
  blend,    // each pair's nearest window, weighted by blend_weights of their power distances
            // (width window_blend_width): ΔR from those windows, the posture change from the
            // pairs' whole clips, direction-averaged as core's blend (default)
};

struct TransferSettings {
  // Default from the evaluation on Bandai-Namco (docs/EVALUATION.md): core well ahead
  // of windowed and generalized under every protocol; segmented ties it on dev's single
  // actions and gains only on joined clips (docs/DESIGN.md).
  Method method = Method::core;
  DcPolicy dc = DcPolicy::signed_mean;
  // s[ω] = R[ω] / max R (Eq. 5). With a large mean angle the DC bin is the maximum
  // and s ≈ 0 everywhere else; taking the max over AC bins (mean removed) avoids that.
  bool s_over_ac = true;
  // Window lengths for windowed/generalized, in seconds; each frame's result is the mean
  // over the scales. One 2 s window covers a step cycle or a gesture at any frame rate
  // (the paper's 17, 19, 21 frames at 120 fps, paper_window_seconds(), all round to 5
  // frames at 30 fps: one scale of a sixth of a second). Chosen on the dev split with
  // disjoint judges among the paper's, 1 s and 2 s (docs/DESIGN.md).
  std::vector<double> window_seconds = {2.0};
  int k_neighbours = 1;            // WindowSelection::nearest: reference windows blended per target window
  // Windowed/generalized: σ in seconds of a Gaussian over time applied to each frame's
  // blended style difference (ΔR, Δμ) before Eq. 5, and (generalized) to Eq. 8's phase
  // targets; three box filters (spectral/smoothing.hpp). 0 leaves it per frame (the paper),
  // where the nearest window, and so the change, may switch from frame to frame. 0.5
  // was chosen on the dev split with disjoint judges among {0, 0.25, 0.5, 1} (docs/DESIGN.md): jerk of the paper windows' output 793 -> 61.5 (real 60.3),
  // measured with the nearest-window pick, the default then.
  double delta_smoothing_seconds = 0.5;
  Pairing pairing = Pairing::dtw;
  // blend, width 1.5: chosen on the dev split with disjoint judges by the rule that chose
  // core's blend (the mean over action and family of the smallest gain over the paper's
  // core across the four judges): 0.0 against nearest's −7.45, among widths {0.5, 0.75,
  // 1, 1.5, 2, 3} (−2.7, −1.5, −0.6, 0.0, −0.3, −0.3). docs/DESIGN.md.
  WindowSelection window_selection = WindowSelection::blend;
  // WindowSelection::blend: kernel width as a multiple of the median of the pairs' nearest
  // window distances to the target window (as blend_width is for whole clips).
  double window_blend_width = 1.5;
  // Default blend with ac = eq5, width 1.5: the rule of scripts/eval/select-default.py
  // (docs/EVALUATION-variants.md) keeps it unless a variant that keeps its action and
  // stays within 1.25x the real clips' jerk and low-foot speed beats its mean dev
  // recognition (action and family protocols, four judges) by more than 2 points.
  SourceSelection selection = SourceSelection::blend;
  // SourceSelection::blend: kernel width σ as a multiple of the median power distance
  // of the pairs to the target (small: only the nearest actions count; large: all alike).
  double blend_width = 1.5;
  // Core: the AC change (ratio: P^s/P^r, Eq. 6 power of styled over neutral, clamped to
  // [1/4, 4]). Default eq5. `ratio` scores higher with judges that share the sources'
  // training clips, but not with disjoint judges, where it loses on dynamics: it fits the
  // judge rather than carrying style (docs/QUALITY.md).
  AcPolicy ac = AcPolicy::eq5;
  // κ of the amplitude ratio's prior (transfer/style_delta.hpp): 0 takes P^s/P^r as is.
  // 0.5 was best on dev for `ratio` with the shared judges.
  double ratio_prior = 0.5;
  double lambda_s = 1.0;           // Eq. 8 smoothness weight (paper: 1)
  // Eq. 8's phase weights enter only as their ratio: with both phase terms squared,
  // scaling λa and λb together (the paper's footnote: λa = λb = mean(R)/(π/2)) leaves
  // the phase solution unchanged, so there is no setting for their common scale.
  double lambda_b_ratio = 1.0;     // λb / λa
  PhaseTerm phase_term = PhaseTerm::style_change;
  // Method::segmented: where the target is cut (where the pose and speed change), and
  // the crossfade, in seconds, over which one segment's change gives way to the next's
  // (centred on the cut; shortened to fit the segments on either side).
  motion::SegmentSettings segments;
  double segment_crossfade_seconds = 0.5;
  bool foot_cleanup = true;        // remove foot sliding after the transfer (§4)
  FootSettings feet;
  spectral::PowerSettings power;
  motion::MotionSettings motion;
};

// The kinds of value a setting takes in JSON (schemas/transfer-config.schema.json).
enum class SettingType {
  number,   // a finite number in [lo, hi]
  integer,  // a whole number in [lo, hi] (3.0 counts, as JSON Schema's "integer")
  boolean,
  choice,   // one of `choices`, spelled as the enum's values in declaration order
  numbers,  // 1 to max_items numbers, each in [lo, hi]
  names,    // a list of strings, any length
};

// One transfer setting, declared once in setting_table(). The config parser and
// to_json (settings_json.hpp), the generated JSON Schema, the eval method modifiers
// (eval/loo.hpp) and the enums' spellings all read this; tests hold the checked-in
// schema and the fuzz dictionary to it.
struct SettingSpec {
  std::string_view key = {};  // JSON key; "group.key" for a key inside the `feet` or `segments` object
  SettingType type = SettingType::number;
  double lo = 0, hi = 0;                  // number, integer: inclusive bounds; numbers: each item's
  int max_items = 0;                      // numbers: at most this many items (at least 1)
  std::vector<std::string_view> choices = {};  // choice: the spellings, in the enum's order
  // The eval method modifier ("bw" in core+bw=1.5; "" for none). A boolean's alias is a
  // flag that turns the setting off (core+nofoot); `preset` names a value the alias may
  // take instead of a number list (win=paper).
  std::string_view alias = {};
  std::string_view preset = {};
  std::vector<double> (*preset_value)() = nullptr;
  // StyleDb::build reads it: a database built with another value refuses the job
  // (StyleDb::check_settings), for the methods that read what it changes.
  bool database = false;
  std::string_view description = {};  // the schema's description ("": none)
  // The value as JSON (a choice: its index) and back; `set` gets a value already checked
  // against the type and bounds.
  nlohmann::json (*get)(const TransferSettings&) = nullptr;
  void (*set)(TransferSettings&, const nlohmann::json&) = nullptr;
};

// Every setting of TransferSettings, in the order of its members. The groups (`feet`,
// `segments`) are the keys before a dot.
const std::vector<SettingSpec>& setting_table();
// The setting with this JSON key ("feet.soft_reach"), or its eval alias; nullptr if none.
const SettingSpec* find_setting(std::string_view key);
const SettingSpec* find_setting_alias(std::string_view alias);

std::string to_string(Method m);
std::string to_string(DcPolicy p);
std::string to_string(PhaseTerm p);
// The paper's windows (§4): 17, 19 and 21 frames at 120 fps, in seconds.
std::vector<double> paper_window_seconds();
std::string to_string(Pairing p);
std::string to_string(SourceSelection s);
std::string to_string(AcPolicy p);
std::string to_string(WindowSelection w);
Result<Method> parse_method(const std::string& s);

}  // namespace stylefill::transfer
