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

// The core blend's inputs for one target: the pairs grouped by neutral clip and the
// clips' spectra on its DOFs (the database's, or its view on the target's layout, made
// once per layout; grouped here for a job the database's groups do not serve), and each
// group's weight by whole-clip power similarity (a pair's distance is its neutral
// clip's, as rank_pairs: its weight is its group's).
struct BlendInputs {
  std::shared_ptr<const LayoutView> view;
  std::optional<PairGroups> made;
  const PairGroups* groups = nullptr;
  std::vector<const ClipSpectrum*> spectra;
  std::vector<double> weights;
};

void blend_inputs(const motion::Motion& target, const Eigen::VectorXd& power, const StyleDb& db,
                  const TransferSettings& settings, const spectral::FftPlans& plans, BlendInputs& in) {
  const bool same = target.dofs == db.layout();
  if (!same) {
    in.view = db.on_layout(target.dofs, settings.ratio_prior, plans);
    assert(in.view && "a target the database does not serve (stylize checks)");
  }
  in.spectra.resize(db.clips().size());
  for (std::size_t c = 0; c < in.spectra.size(); ++c)
    in.spectra[c] = same ? &db.clip_spectrum_of(static_cast<int>(c)) : &in.view->spectra[c];
  const bool reads_ratios = settings.ac != AcPolicy::eq5;
  in.groups = same ? db.pair_groups(settings.ratio_prior, reads_ratios) : &in.view->groups;
  if (in.groups && reads_ratios && !in.groups->ratios) in.groups = nullptr;  // a view of a database made for Eq. 5
  if (!in.groups) {
    const auto pairs = db.pair_indices();
    in.made = group_pairs(in.spectra, pairs, pair_postures(in.spectra, pairs, target, settings.ratio_prior), reads_ratios);
    in.groups = &*in.made;
  }
  const std::size_t G = in.groups->neutral.size();
  std::vector<double> distance(G);
  for (std::size_t k = 0; k < G; ++k) distance[k] = std::sqrt((db.clip_power_of(in.groups->neutral[k]) - power).squaredNorm());
  in.weights.resize(G);
  group_weights(distance, in.groups->pairs_in, settings.blend_width, in.weights);
}

// The database's clip_power is clip_power(clip_spectrum(target, layout)), and
// check_settings made its power settings the job's. `own`, if given, is
// clip_spectrum(target, target.dofs).
Eigen::VectorXd target_power(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                             const spectral::FftPlans& target_plans, Workspace& workspace, const ClipSpectrum* own) {
  return own && target.dofs == db.layout() ? clip_power(*own, settings.power)
                                           : db.clip_power(target, target_plans, workspace.fft);
}

// Core (Eq. 5 on the whole clip) of `target` into `output`, a copy of it; `share` gets
// each database clip's share of the change (TransferUsage::clip_share). `plans` must
// hold the database's clip lengths (for a target of another layout), `target_plans` the
// target's. `own`, if given, is clip_spectrum(target, target.dofs): the power and
// Eq. 5's target spectra are read from it instead of being computed again. `given`, if
// set, is blend_core's blend of this target.
Status run_core(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                const spectral::FftPlans& plans, const spectral::FftPlans& target_plans, Workspace& workspace,
                motion::Motion& output, std::vector<double>& share, const ClipSpectrum* own = nullptr,
                const CoreBlend* given = nullptr) {
  StyleDelta delta;
  const StyleDelta* use = &delta;
  if (settings.selection == SourceSelection::blend) {
    if (!given) {
      const motion::Motion* targets[] = {&target};
      const ClipSpectrum* owns[] = {own};
      CoreBlend made = std::move(blend_core(targets, owns, db, settings, plans, target_plans, workspace).front());
      delta = std::move(made.delta);
      share = std::move(made.share);
    } else {
      use = &given->delta;
      share = given->share;
    }
  } else {
    share.assign(db.clips().size(), 0.0);
    const auto ranked = db.rank_pairs(target_power(target, db, settings, target_plans, workspace, own));
    assert(!ranked.empty());
    delta = delta_of(db, ranked.front().first, target, settings, plans, workspace);
    share[db.pairs()[ranked.front().first].styled] = share[db.pairs()[ranked.front().first].neutral] = 1.0;
  }
  const CoreTransferJob job{&target, use, &settings, &target_plans, &workspace.fft, &output, own};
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
    return run_core(target, db, settings, plans, plans, ws, out.motion, out.usage.clip_share, analysis.spectrum);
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
  out.usage.clip_share.assign(db.clips().size(), 0.0);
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
    for (std::size_t c = 0; c < share.size(); ++c) out.usage.clip_share[c] += share[c] * (b[s + 1] - b[s]) / T;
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

std::vector<CoreBlend> blend_core(std::span<const motion::Motion* const> targets,
                                  std::span<const ClipSpectrum* const> own, const StyleDb& db,
                                  const TransferSettings& settings, const spectral::FftPlans& plans,
                                  const spectral::FftPlans& target_plans, Workspace& workspace) {
  assert(own.size() == targets.size());
  const std::size_t T = targets.size();
  std::vector<BlendInputs> in(T);
  for (std::size_t t = 0; t < T; ++t)
    blend_inputs(*targets[t], target_power(*targets[t], db, settings, target_plans, workspace, own[t]), db, settings,
                 plans, in[t]);
  std::vector<CoreBlend> out(T);
  // The targets that share groups (and so spectra) are blended at once.
  std::vector<char> done(T, 0);
  for (std::size_t t0 = 0; t0 < T; ++t0) {
    if (done[t0]) continue;
    std::vector<std::size_t> batch;
    for (std::size_t t = t0; t < T; ++t)
      if (!done[t] && in[t].groups == in[t0].groups) {
        batch.push_back(t);
        done[t] = 1;
      }
    std::vector<std::span<const double>> weights;
    std::vector<int> frames;
    for (std::size_t t : batch) {
      weights.push_back(in[t].weights);
      frames.push_back(targets[t]->frame_count);
    }
    std::vector<StyleDelta> deltas = blend_groups(in[t0].spectra, *in[t0].groups, weights, frames);
    for (std::size_t b = 0; b < batch.size(); ++b) {
      CoreBlend& o = out[batch[b]];
      o.delta = std::move(deltas[b]);
      o.share.assign(db.clips().size(), 0.0);
      group_shares(*in[batch[b]].groups, in[batch[b]].weights, o.share);
    }
  }
  return out;
}

Result<StylizeOutcome> stylize(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                               const spectral::FftPlans& plans, Workspace& workspace, const TargetAnalysis& analysis) {
  SF_TRY(db.check_settings(settings));
  SF_TRY(db.check_dofs(target.dofs));
  StylizeOutcome out{target, {}};
  // A spectrum of another shape cannot be the target's (its content is the caller's word).
  if (analysis.spectrum && !analysis.spectrum->fits(target.frame_count, target.dofs.size()))
    return make_error(ErrorCode::internal,
                      "stylize: the given target spectrum does not have the target's length and DOFs, or its phases");
  if (settings.method == Method::core) {
    SF_TRY(run_core(target, db, settings, plans, plans, workspace, out.motion, out.usage.clip_share, analysis.spectrum,
                    analysis.blend));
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
