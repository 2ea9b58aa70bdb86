#pragma once
// The whole per-clip pipeline that `transfer` and `enhance` share: split the target
// into DOFs, stylize, rebuild channels, clean foot sliding, and measure what happened.

#include <memory>
#include <optional>
#include <vector>

#include "stylefill/motion/animation.hpp"
#include "stylefill/transfer/foot_plants.hpp"
#include "stylefill/transfer/spectrum_cache.hpp"
#include "stylefill/transfer/stylize.hpp"

namespace stylefill::transfer {

// Quality numbers that go into provenance.
struct ClipMetrics {
  double skate_input = 0, skate_raw = 0, skate_clean = 0;  // skeleton heights per second
  int contact_frames = 0;       // planted leg-frames found in the input
  int legs = 0, legs_skipped = 0;
  double mean_abs_dof_change = 0;  // mean |stylized − target| over DOFs and frames (deg / units)
  double max_root_path_deviation = 0;  // must be 0
  double max_foot_lift = 0;            // the largest lift of an out-of-reach planted foot, heights
};

struct ClipResult {
  motion::Animation animation;
  TransferUsage usage;
  ClipMetrics metrics;
};

// What the pipeline needs of a target that does not depend on the style: its DOFs
// (decomposed with the style databases' rotation reference), the motion root's world
// path, legs, foot contacts and skate. A fill stylizes each neutral clip once per
// style: prepare it once and reuse it for every style. The channels are not kept (the
// output is composed from the DOFs), nor the other joints' positions.
struct PreparedTarget {
  motion::SkeletonPtr skeleton;
  int frame_count = 0;
  std::shared_ptr<const motion::Motion> motion;
  std::vector<Eigen::Vector3d> root_path;  // world position of motion->root_joint per frame (empty: no root)
  std::vector<Leg> legs;
  Contacts contacts;
  double height = 0;  // motion::skeleton_height
  double skate = 0;   // foot_skate of the input
  // The joints whose world positions the pipeline reads: the legs' feet (contacts,
  // skate, foot locks) and the motion root (its path); FK computes only their chains.
  std::vector<int> fk_joints;
  // Style-independent analysis, when prepare_target was given FFT plans: the whole-clip
  // spectra on its own DOFs, with phases, and, for `segmented` by motion or on a grid, its change
  // points (what stylize() would otherwise compute once per style; TargetAnalysis).
  std::shared_ptr<const ClipSpectrum> spectrum;
  std::optional<std::vector<int>> change_points;
  motion::SegmentSettings segments;  // the settings change_points were found with
  TargetAnalysis analysis() const;
};

// Prepares `target`. `decomposed`, when given, must be the target decomposed with
// `settings.motion` and `reference` (a library clip's motion); else it is computed.
// With `plans` (prepared for the target's length) the style-independent analysis that
// settings.method reads is computed too, its spectra taken from and kept in `spectra`
// when given; stylizing with other settings than these recomputes what differs.
Result<PreparedTarget> prepare_target(std::shared_ptr<const motion::Animation> target, const TransferSettings& settings,
                                      const motion::RotationReferencePtr& reference,
                                      std::shared_ptr<const motion::Motion> decomposed = nullptr,
                                      const spectral::FftPlans* plans = nullptr, SpectrumCache* spectra = nullptr);

// Stylizes a prepared target with `db`. Plans for the target's length must be
// prepared. A target decomposed around another rotation reference than db's is refused.
// `blend`, if given, is blend_core's for this target, db and settings (core only).
Result<ClipResult> stylize_clip(const PreparedTarget& target, const StyleDb& db, const TransferSettings& settings,
                                const spectral::FftPlans& plans, Workspace& workspace, const CoreBlend* blend = nullptr);

// prepare_target, then stylize_clip: for a target stylized once.
Result<ClipResult> stylize_clip(const motion::Animation& target, const StyleDb& db, const TransferSettings& settings,
                                const spectral::FftPlans& plans, Workspace& workspace);

}  // namespace stylefill::transfer
