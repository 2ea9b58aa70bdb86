#pragma once
// When a generated clip is stale: what it was made from, as digests its provenance
// records (`inputs`), against the same digests of the corpus as it stands. Checking
// reads the digests and the library's records; no fill is recomputed.
//
// A fill of cell (action, style) from neutral clip T on skeleton topology K reads:
//   target              T's content hash;
//   style_database      the captured clips of K in the neutral style or `style`, of
//                       the actions that have both (labels and content hashes,
//                       canonical order): the clips its style database is built from;
//   rotation_reference  K's reference (the mean of K's neutral clips), by its bits;
//   settings            the transfer settings (their JSON, and the motion settings
//                       the JSON leaves out);
//   engine              kFillEngine, the version of the bytes a fill writes for given
//                       inputs, raised with any change to the tool that moves them.
// So a styled clip added, replaced or removed stales only its style's fills on its
// topology. A neutral clip stales its own fills, the fills of every style its action
// teaches, and every fill of its topology when it moves the reference (its rotations
// enter the mean; a change of root position alone does not).

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "stylefill/motion/motion.hpp"
#include "stylefill/transfer/settings.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::enhance {

// Raised whenever the same inputs give other bytes (the determinism digests change).
inline constexpr int kFillEngine = 3;

struct FillInputs {
  std::string target, style_database, rotation_reference, settings;  // SHA-256 hex digests
  int engine = kFillEngine;
  bool operator==(const FillInputs&) const = default;
};

// The clips the style database of `style` on topology `skeleton` is built from: the
// captured clips of that topology in the neutral style or `style`, of the actions that
// have both, in library order (StyleDb::build keeps exactly these).
std::vector<const transfer::LibraryClip*> style_database_clips(std::span<const transfer::LibraryClip> library,
                                                               const std::string& neutral, const std::string& style,
                                                               const std::string& skeleton);

// The digests (see above). `clips` are a style database's clips, in any order (the
// digest sorts them canonically): the fill hashes what StyleDb::build kept, the plan
// style_database_clips, so a plan that disagrees with the build reads stale, never fresh.
std::string target_digest(const transfer::LibraryClip& target);
std::string style_database_digest(std::span<const transfer::LibraryClip* const> clips);
std::string rotation_reference_digest(const motion::RotationReference& reference);
std::string settings_digest(const transfer::TransferSettings& settings);

// Provenance's `inputs` object, and back: `text` as Corpus::provenance_member gives it
// ("" when absent: the clip was made before inputs were recorded).
nlohmann::json inputs_json(const FillInputs& in);
Result<FillInputs> parse_inputs(const std::string& text, const std::string& source);

// Why a generated clip is stale, one word per input that changed.
// target_removed, cell_captured (the cell has captured clips now) and cell_unfillable
// (the style has no source on the skeleton any more): no input makes the clip any more.
// engine_newer: made by a newer stylefill; listed, but a refresh refuses to remake it.
enum class StaleReason {
  target_changed, target_removed, cell_captured, cell_unfillable, style_database, rotation_reference, settings,
  engine, engine_newer, unrecorded
};
const char* to_string(StaleReason r);
nlohmann::json reasons_json(std::span<const StaleReason> reasons);  // their names
// The reasons `recorded` differs from `current` (empty: fresh).
std::vector<StaleReason> stale_reasons(const FillInputs& recorded, const FillInputs& current);

}  // namespace stylefill::enhance
