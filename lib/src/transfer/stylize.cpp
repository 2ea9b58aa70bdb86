#include "stylefill/transfer/stylize.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <optional>

#include "stylefill/motion/segments.hpp"
#include "stylefill/transfer/grouped_blend.hpp"
#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

namespace {

// The delta of pair p on the target's DOFs. The database caches whole-clip spectra on
// its layout; a target with another layout gets them recomputed on its own.
StyleDelta delta_of(const StyleDb& db, int p, const motion::Motion& target, const TransferSettings& settings,
                    const spectral::FftPlans& plans, Workspace& ws) {
  const StylePair& pair = db.pairs()[p];
  if (target.dofs == db.layout())
    return pair_delta(db.clip_spectrum_of(pair.styled), db.clip_spectrum_of(pair.neutral), target, settings.ratio_prior);
  const ClipSpectrum src = clip_spectrum(*db.clips()[pair.styled].motion, target.dofs, plans, ws.fft);
  const ClipSpectrum ref = clip_spectrum(*db.clips()[pair.neutral].motion, target.dofs, plans, ws.fft);
  return pair_delta(src, ref, target, settings.ratio_prior);
}

// Core (Eq. 5 on the whole clip) of `target` into `output`, a copy of it; `share` gets
// each pair's share of the change. `plans` must hold the database's clip lengths (for
// a target of another layout), `target_plans` the target's.
// `own`, if given, is clip_spectrum(target, target.dofs): the power and Eq. 5's target
// spectra are read from it instead of being computed again.
Status run_core(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                const spectral::FftPlans& plans, const spectral::FftPlans& target_plans, Workspace& workspace,
                motion::Motion& output, std::vector<double>& share, const ClipSpectrum* own = nullptr) {
  // The database's clip_power is clip_power(clip_spectrum(target, layout)), and
  // check_settings made its power settings the job's.
  const Eigen::VectorXd power = own && target.dofs == db.layout()
                                    ? clip_power(*own, settings.power)
                                    : db.clip_power(target, target_plans, workspace.fft);
  share.assign(db.pairs().size(), 0.0);
  StyleDelta delta;
  if (settings.selection == SourceSelection::blend) {
    // Every pair, in database order, weighted by whole-clip power similarity.
    const int P = static_cast<int>(db.pairs().size());
    // The clips' spectra and the pairs' postures on the target's DOFs: the database's,
    // or its view on the target's layout (made once per layout, not per target).
    const bool same = target.dofs == db.layout();
    const std::shared_ptr<const LayoutView> view = same ? nullptr : db.on_layout(target, settings.ratio_prior, plans);
    std::vector<const ClipSpectrum*> spectra(db.clips().size());
    for (std::size_t c = 0; c < spectra.size(); ++c)
      spectra[c] = same ? &db.clip_spectrum_of(static_cast<int>(c)) : &view->spectra[c];
    // The pairs grouped by neutral clip (grouped_blend.hpp): the database's or the view's;
    // grouped here for another ratio prior.
    const PairGroups* groups = same ? db.pair_groups(settings.ratio_prior) : &view->groups;
    std::optional<PairGroups> made;
    if (!groups) {
      const auto pairs = db.pair_indices();
      made = group_pairs(spectra, pairs, pair_postures(spectra, pairs, target, settings.ratio_prior));
      groups = &*made;
    }
    // A pair's distance is its neutral clip's (as rank_pairs), so its weight is its group's.
    const std::size_t G = groups->neutral.size();
    std::vector<double> group_w(G), distance(G);
    for (std::size_t k = 0; k < G; ++k) distance[k] = std::sqrt((db.clip_power_of(groups->neutral[k]) - power).squaredNorm());
    group_weights(distance, groups->pairs_in, settings.blend_width, group_w);
    delta = blend_groups(spectra, *groups, group_w, target);
    // A pair's share: its group's weight over the sum.
    double wsum = 0;
    for (int p = 0; p < P; ++p) wsum += group_w[groups->group_of_pair[p]];
    for (int p = 0; p < P; ++p) share[p] = group_w[groups->group_of_pair[p]] / wsum;
  } else {
    const auto ranked = db.rank_pairs(power);
    assert(!ranked.empty());
    delta = delta_of(db, ranked.front().first, target, settings, plans, workspace);
    share[ranked.front().first] = 1.0;
  }
  const CoreTransferJob job{&target, &delta, &settings, &target_plans, &workspace.fft, &output, own};
  SF_TRY(job.validate());
  job.run();
  return {};
}

// Segmented: core on each segment between the change points, over the segment widened
// by half the crossfade on each side, and each segment's change (output − input)
// weighted by a ramp across every cut, so the weights sum to 1 at every frame. A clip
// of one segment is core exactly. Segment lengths other than the target's get FFT plans
// in the workspace (per thread, so preparing them is safe).
Status run_segmented(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                     const spectral::FftPlans& plans, Workspace& ws, const TargetAnalysis& analysis,
                     StylizeOutcome& out) {
  const bool given = analysis.change_points && analysis.segments == settings.segments;
  const std::vector<int> cuts = given ? *analysis.change_points : motion::change_points(target, settings.segments);
  out.usage.segment_starts = {0};
  out.usage.segment_starts.insert(out.usage.segment_starts.end(), cuts.begin(), cuts.end());
  if (cuts.empty()) {
    return run_core(target, db, settings, plans, plans, ws, out.motion, out.usage.pair_share, analysis.spectrum);
  }
  const int T = target.frame_count;
  std::vector<int> b = out.usage.segment_starts;
  b.push_back(T);
  const int S = static_cast<int>(b.size()) - 1;
  // Half-widths of the ramps at each cut, at most half of either neighbouring segment.
  const int want = static_cast<int>(std::lround(settings.segment_crossfade_seconds / target.frame_time / 2));
  std::vector<int> half(b.size(), 0);
  for (int j = 1; j < S; ++j) half[j] = std::max(0, std::min({want, (b[j] - b[j - 1]) / 2, (b[j + 1] - b[j]) / 2}));
  std::vector<double> change(static_cast<std::size_t>(target.dof_count()) * T, 0.0);
  out.usage.pair_share.assign(db.pairs().size(), 0.0);
  std::vector<double> share, weight;
  // The weight the segment after a cut gets at frame f: a ramp over [cut − h, cut + h)
  // (a step at the cut when h = 0); the segment before it gets 1 − that.
  auto ramp_up = [](int f, int cut, int h) {
    return h == 0 ? (f >= cut ? 1.0 : 0.0) : std::clamp((f - (cut - h) + 0.5) / (2.0 * h), 0.0, 1.0);
  };
  for (int s = 0; s < S; ++s) {
    const int lo = b[s] - half[s], hi = b[s + 1] + half[s + 1];
    const motion::Motion piece = motion::slice_motion(target, lo, hi);
    const int n = hi - lo;
    if (n > ws.fft.capacity())
      return make_error(ErrorCode::internal, "segmented transfer: the workspace's FFT scratch is shorter than a segment");
    if (!plans.find(n)) ws.segment_plans.prepare(n);
    const spectral::FftPlans& piece_plans = plans.find(n) ? plans : ws.segment_plans;
    motion::Motion styled = piece;
    SF_TRY(run_core(piece, db, settings, plans, piece_plans, ws, styled, share));
    for (std::size_t p = 0; p < share.size(); ++p) out.usage.pair_share[p] += share[p] * (b[s + 1] - b[s]) / T;
    // The segment's weight per frame of the piece, then its change DOF by DOF ([dof][frame]).
    weight.resize(n);
    for (int f = lo; f < hi; ++f) {
      double w = 1.0;
      if (s > 0) w = std::min(w, ramp_up(f, b[s], half[s]));
      if (s + 1 < S) w = std::min(w, 1.0 - ramp_up(f, b[s + 1], half[s + 1]));
      weight[f - lo] = w;
    }
    for (int d = 0; d < target.dof_count(); ++d) {
      const std::span<const double> out_d = styled.dof(d), in_d = piece.dof(d);
      double* acc = change.data() + static_cast<std::size_t>(d) * T + lo;
      for (int i = 0; i < n; ++i)
        if (weight[i] != 0) acc[i] += weight[i] * (out_d[i] - in_d[i]);
    }
  }
  for (std::size_t i = 0; i < change.size(); ++i) out.motion.values[i] = target.values[i] + change[i];
  return {};
}

}  // namespace

Result<StylizeOutcome> stylize(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                               const spectral::FftPlans& plans, Workspace& workspace, const TargetAnalysis& analysis) {
  SF_TRY(db.check_settings(settings));
  StylizeOutcome out{target, {}};
  // A spectrum of another shape cannot be the target's (its content is the caller's word).
  if (analysis.spectrum && (analysis.spectrum->n != target.frame_count ||
                            analysis.spectrum->present.size() != target.dofs.size()))
    return make_error(ErrorCode::internal, "stylize: the given target spectrum does not have the target's length and DOFs");
  if (settings.method == Method::core) {
    SF_TRY(run_core(target, db, settings, plans, plans, workspace, out.motion, out.usage.pair_share, analysis.spectrum));
    return out;
  }
  if (settings.method == Method::segmented) {
    SF_TRY(run_segmented(target, db, settings, plans, workspace, analysis, out));
    return out;
  }
  WindowedTransferJob job{&target, &db, &settings, &workspace, &out.motion, &out.usage};
  SF_TRY(job.validate());
  job.run();
  return out;
}

}  // namespace stylefill::transfer
