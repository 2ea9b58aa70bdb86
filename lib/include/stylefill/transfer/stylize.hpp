#pragma once
// One entry point for all three methods: stylize a target motion with a StyleDb.
// The caller prepares FFT plans for the target's length (FftPlans::prepare is not
// thread safe) and owns one Workspace per thread.

#include <span>
#include <vector>

#include "stylefill/transfer/windowed.hpp"

namespace stylefill::transfer {

struct StylizeOutcome {
  motion::Motion motion;  // stylized DOFs, the target's root path and fixed channels
  TransferUsage usage;    // share of each StyleDb clip
};

// The core blend of one target (SourceSelection::blend): the style delta Eq. 5 applies,
// and each database clip's share of it (TransferUsage::clip_share).
struct CoreBlend {
  StyleDelta delta;
  std::vector<double> share;
};

// The core blends of several targets with one database, as core computes each (the same
// bits): those on one DOF layout are blended at once (blend_groups of a batch), so every
// database clip is read once for all of them. `own[t]` is clip_spectrum(target, its
// DOFs) or null; `plans` hold the database's clip lengths, `target_plans` the targets'.
// The caller has checked db.check_settings(settings) and db.serves(each target's DOFs),
// as stylize() does.
std::vector<CoreBlend> blend_core(std::span<const motion::Motion* const> targets,
                                  std::span<const ClipSpectrum* const> own, const StyleDb& db,
                                  const TransferSettings& settings, const spectral::FftPlans& plans,
                                  const spectral::FftPlans& target_plans, Workspace& workspace);

// What a caller may have computed once for a target it stylizes in many styles (a
// fill's prepared targets). Each is used only where stylize() would compute the same
// thing itself (spectra: core, and segmented on an uncut clip; change points: with the
// same segment settings), so results do not change; null members are computed. They
// must be of this target: only a spectrum's shape is checked.
struct TargetAnalysis {
  const ClipSpectrum* spectrum = nullptr;  // clip_spectrum(target, target.dofs)
  // motion::change_points(target, segments), for `segmented` by motion or on a grid.
  const std::vector<int>* change_points = nullptr;
  motion::SegmentSettings segments;  // the settings change_points were found with
  // blend_core's blend of this target with this database and settings, for `core` with
  // the blend (made with other targets at once).
  const CoreBlend* blend = nullptr;
};

// Runs settings.method. `core` uses the pair whose neutral clip is nearest in
// whole-clip skeletal power (Table 1) or the blend; the windowed methods pick per
// window; `segmented` runs core on each segment between the target's change points
// (motion/segments.hpp) and crossfades the segments' changes. Refuses settings the database was not built for (StyleDb::check_settings)
// and a windowed job that fails its validate().
Result<StylizeOutcome> stylize(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                               const spectral::FftPlans& plans, Workspace& workspace,
                               const TargetAnalysis& analysis = {});

}  // namespace stylefill::transfer
