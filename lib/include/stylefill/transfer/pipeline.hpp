#pragma once
// The whole per-clip pipeline that `transfer` and `enhance` share: split the target
// into DOFs, stylize, rebuild channels, clean foot sliding, and measure what happened.

#include "stylefill/motion/animation.hpp"
#include "stylefill/transfer/stylize.hpp"

namespace stylefill::transfer {

// Quality numbers that go into provenance.
struct ClipMetrics {
  double skate_input = 0, skate_raw = 0, skate_clean = 0;  // skeleton heights per second
  int contact_frames = 0;       // planted leg-frames found in the input
  int legs = 0, legs_skipped = 0;
  double mean_abs_dof_change = 0;  // mean |stylized − target| over DOFs and frames (deg / units)
  double max_root_path_deviation = 0;  // must be 0
};

struct ClipResult {
  motion::Animation animation;
  TransferUsage usage;
  ClipMetrics metrics;
};

// Stylizes `target` with `db`. Plans for the target's length must be prepared.
Result<ClipResult> stylize_clip(const motion::Animation& target, const StyleDb& db, const TransferSettings& settings,
                                const spectral::FftPlans& plans, Workspace& workspace);

}  // namespace stylefill::transfer
