#include "stylefill/transfer/stylize.hpp"

#include <cassert>
#include <cmath>

#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

namespace {

bool same_layout(const std::vector<motion::DofInfo>& a, const std::vector<motion::DofInfo>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t d = 0; d < a.size(); ++d)
    if (a[d].kind != b[d].kind || a[d].joint != b[d].joint || a[d].channel != b[d].channel) return false;
  return true;
}

// The delta of pair p on the target's DOFs. The database caches whole-clip spectra on
// its layout; a target with another layout gets them recomputed on its own.
StyleDelta delta_of(const StyleDb& db, int p, const motion::Motion& target, const TransferSettings& settings,
                    const spectral::FftPlans& plans, Workspace& ws) {
  const StylePair& pair = db.pairs()[p];
  if (same_layout(target.dofs, db.layout()))
    return pair_delta(db.clip_spectrum_of(pair.styled), db.clip_spectrum_of(pair.neutral), target, settings.ratio_prior);
  const ClipSpectrum src = clip_spectrum(*db.clips()[pair.styled].motion, target.dofs, plans, ws.fft);
  const ClipSpectrum ref = clip_spectrum(*db.clips()[pair.neutral].motion, target.dofs, plans, ws.fft);
  return pair_delta(src, ref, target, settings.ratio_prior);
}

}  // namespace

Result<StylizeOutcome> stylize(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                               const spectral::FftPlans& plans, Workspace& workspace) {
  SF_TRY(db.check_settings(settings));
  StylizeOutcome out{target, {}};
  if (settings.method == Method::core) {
    const Eigen::VectorXd power = db.clip_power(target, plans, workspace.fft);
    out.usage.pair_share.assign(db.pairs().size(), 0.0);
    StyleDelta delta;
    if (settings.selection == SourceSelection::blend) {
      // Every pair, in database order, weighted by power similarity.
      const auto ranked = db.rank_pairs(power);
      std::vector<double> distance(db.pairs().size());
      for (const auto& [p, d2] : ranked) distance[p] = std::sqrt(d2);
      const std::vector<double> w = blend_weights(distance, settings.blend_width);
      std::vector<StyleDelta> deltas;
      deltas.reserve(db.pairs().size());
      for (int p = 0; p < static_cast<int>(db.pairs().size()); ++p) deltas.push_back(delta_of(db, p, target, settings, plans, workspace));
      delta = blend_deltas(deltas, w);
      double wsum = 0;
      for (double x : w) wsum += x;
      for (std::size_t p = 0; p < w.size(); ++p) out.usage.pair_share[p] = w[p] / wsum;
    } else {
      const auto ranked =
          settings.selection == SourceSelection::validated ? db.rank_pairs_validated(power) : db.rank_pairs(power);
      assert(!ranked.empty());
      delta = delta_of(db, ranked.front().first, target, settings, plans, workspace);
      out.usage.pair_share[ranked.front().first] = 1.0;
    }
    CoreTransferJob{&target, &delta, &settings, &plans, &workspace.fft, &out.motion}.run();
    return out;
  }
  WindowedTransferJob job{&target, &db, &settings, &workspace, &plans, &out.motion, &out.usage};
  SF_TRY(job.validate());
  job.run();
  return out;
}

}  // namespace stylefill::transfer
