#include "stylefill/transfer/stylize.hpp"

#include <cassert>

namespace stylefill::transfer {

StylizeOutcome stylize(const motion::Motion& target, const StyleDb& db, const TransferSettings& settings,
                       const spectral::FftPlans& plans, Workspace& workspace) {
  StylizeOutcome out{target, {}};
  if (settings.method == Method::core) {
    const Eigen::VectorXd power = db.clip_power(target, plans, workspace.fft);
    const auto ranked =
        settings.selection == SourceSelection::validated ? db.rank_pairs_validated(power) : db.rank_pairs(power);
    assert(!ranked.empty());
    const StylePair& p = db.pairs()[ranked.front().first];
    // The clip spectra are on the database layout; map them onto the target's DOFs.
    const ClipSpectrum src = clip_spectrum(*db.clips()[p.styled].motion, target.dofs, plans, workspace.fft);
    const ClipSpectrum ref = clip_spectrum(*db.clips()[p.neutral].motion, target.dofs, plans, workspace.fft);
    CoreTransferJob job{&target, &src, &ref, &settings, &plans, &workspace.fft, &out.motion};
    job.run();
    out.usage.pair_share.assign(db.pairs().size(), 0.0);
    out.usage.pair_share[ranked.front().first] = 1.0;
    return out;
  }
  WindowedTransferJob job{&target, &db, &settings, &workspace, &plans, &out.motion, &out.usage};
  job.run();
  return out;
}

}  // namespace stylefill::transfer
