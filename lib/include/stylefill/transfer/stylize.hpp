#pragma once
// One entry point for all three methods: stylize a target motion with a StyleDb.
// The caller prepares FFT plans for the target's length (FftPlans::prepare is not
// thread safe) and owns one Workspace per thread.

#include "stylefill/transfer/windowed.hpp"

namespace stylefill::transfer {

struct StylizeOutcome {
  motion::Motion motion;  // stylized DOFs, the target's root path and fixed channels
  TransferUsage usage;    // share of each StyleDb pair
};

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
