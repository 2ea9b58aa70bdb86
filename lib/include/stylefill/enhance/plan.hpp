#pragma once
// The plan of an enhancement: every missing (action, style) cell, what will be
// stylized to fill it and from which actions the style can be learned, with the
// skeletal-power similarity of those actions to the cell's action (paper Table 1).
// Cells that cannot be filled say why. Read-only: planning never writes.

#include <optional>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/staleness.hpp"
#include "stylefill/transfer/settings.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::transfer {
class SpectrumCache;
}

namespace stylefill::enhance {

// Restrict the plan to some styles / actions (empty: all). Unknown names are a usage
// error listing the known ones.
struct PlanFilter {
  std::vector<std::string> styles, actions;
  bool regenerate = false;      // also plan cells that hold only generated clips
  int max_clips_per_cell = 0;   // stylize at most this many neutral clips per cell (0: all)
  // Also plan the stale generated clips (staleness.hpp): each input whose clip is stale
  // is stylized again, its new clip replacing the old one; stale clips that no input
  // makes any more (target removed, cell captured, cell unfillable) are removed.
  bool refresh = false;
};

struct PlannedInput {
  std::int64_t id = 0;
  std::string name, take, hash;
  int frames = 0;
  bool done = false;  // its generated clip is already stored (an interrupted run)
  std::int64_t replaces = 0;  // refresh: the stale generated clip its new clip replaces (0: none)
};

// A generated clip whose inputs changed since it was made, and how.
struct StaleClip {
  std::int64_t id = 0;
  std::string name, take, hash;
  std::vector<StaleReason> reasons;
  bool removed = false;  // no input makes it any more: refresh deletes it
};

struct StaleCell {
  std::string action, style;
  std::vector<StaleClip> clips;
};

struct SourceAction {
  std::string action;
  double power_distance = 0;  // squared distance of skeletal power (Eq. 6) to the cell's action
};

struct PlanCell {
  std::string action, style;
  std::vector<PlannedInput> inputs;          // neutral clips of the action to stylize
  std::vector<SourceAction> source_actions;  // where the style is learned, nearest first
  long long expected_frames = 0;            // frames still to generate
  long long expected_bytes = 0;              // frame data stored (8 bytes per value)
  std::string unfillable;                    // empty when the cell can be filled
  bool replaces_generated = false;           // --regenerate on a cell with generated clips
};

struct Plan {
  std::string neutral;
  std::vector<PlanCell> cells;  // sorted by (style, action); fillable and not
  std::vector<StaleCell> stale;  // every cell (of the filter) holding stale clips, sorted the same way
  int fillable() const;
  int stale_clips() const;
  // With refresh: the stale clips no input makes any more, to delete.
  std::vector<std::int64_t> removed() const;
  long long total_frames() const;
};

// Plans from the library (captured clips, see library.hpp) and the corpus coverage.
// A cell is planned when it has no clip at all, or only generated clips that do not
// yet cover every neutral input (an interrupted run or a new input), or — with
// regenerate — only generated clips, or — with refresh — stale clips. Stale clips are
// listed whatever the filter's refresh says.
// The neutral clips' whole-clip spectra are taken from `spectra` and put there when
// given (a fill's style databases read the same ones); they are computed on `threads`
// workers (0: OpenMP's default).
Result<Plan> make_plan(const corpus::Corpus& corpus, const std::vector<transfer::LibraryClip>& library,
                       const PlanFilter& filter, const transfer::TransferSettings& settings,
                       transfer::SpectrumCache* spectra = nullptr, int threads = 0);

// The generated take label for the clip stylized from neutral take `take`.
std::string generated_take(const std::string& take);
// The generated clip name: "<input name>--<style>".
std::string generated_name(const std::string& input_name, const std::string& style);

}  // namespace stylefill::enhance
