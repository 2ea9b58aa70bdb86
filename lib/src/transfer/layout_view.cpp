#include <algorithm>
#include <optional>

#include "stylefill/transfer/style_db.hpp"

namespace stylefill::transfer {

namespace {

// The row of `dof` in a clip's kept spectra on the DOFs its database's layout lacks
// (which hold it: StyleDb::serves).
int kept_row(const KeptSpectra& kept, const motion::DofInfo& dof) {
  const std::vector<motion::DofInfo>& extra = kept.on->extra;
  return static_cast<int>(std::find(extra.begin(), extra.end(), dof) - extra.begin());
}

}  // namespace

std::shared_ptr<const LayoutView> StyleDb::on_layout(const std::vector<motion::DofInfo>& dofs, double ratio_prior,
                                                     const spectral::FftPlans& plans) const {
  std::lock_guard<std::mutex> lock(views_mutex_);
  for (const auto& v : views_)
    if (v->dofs == dofs && (!v->groups.ratios || v->ratio_prior == ratio_prior)) return v;
  if (!serves(dofs)) return nullptr;
  auto view = std::make_shared<LayoutView>();
  view->dofs = dofs;
  view->ratio_prior = ratio_prior;
  const int D = static_cast<int>(dofs.size());
  // Per DOF of the target: its row in the layout, or in `missing` (the DOFs the layout
  // lacks, spectra computed clip by clip on them alone: clip_spectrum is per DOF).
  std::vector<int> row(D, -1), missing_row(D, -1);
  std::vector<motion::DofInfo> missing;
  for (int d = 0; d < D; ++d) {
    const auto it = std::find(layout_.begin(), layout_.end(), dofs[d]);
    if (it != layout_.end()) {
      row[d] = static_cast<int>(it - layout_.begin());
    } else {
      missing_row[d] = static_cast<int>(missing.size());
      missing.push_back(dofs[d]);
    }
  }
  view->spectra.resize(clips_.size());
  view->extra.resize(missing.empty() ? 0 : clips_.size());
  std::vector<std::vector<double>> power(clips_.size());
  const int C = static_cast<int>(clips_.size());
#pragma omp parallel
  {
    std::optional<spectral::FftScratch> scratch;  // per thread
    if (!missing.empty()) scratch.emplace(plans.max_length());
#pragma omp for schedule(dynamic, 8)
    for (int c = 0; c < C; ++c) {
      const ClipSpectrum& base = *spectra_[c];
      const KeptSpectra* kept = clips_[c].spectra.get();
      // A clip whose DOFs were let go brings its spectra on the DOFs the layout lacks
      // (serves() checked that they hold these); the others are computed.
      if (!missing.empty() && !kept) view->extra[c] = clip_spectrum(*clips_[c].motion, missing, plans, *scratch, false);
      ClipSpectrum& out = view->spectra[c];
      out.n = base.n;
      out.bins = base.bins;
      out.fs = base.fs;
      out.present.assign(D, 0);
      out.mean.assign(D, 0.0);
      out.rows.assign(D, nullptr);
      for (int d = 0; d < D; ++d) {
        const ClipSpectrum& from = row[d] >= 0 ? base : kept ? kept->extra : view->extra[c];
        const int j = row[d] >= 0 ? row[d] : kept ? kept_row(*kept, dofs[d]) : missing_row[d];
        out.present[d] = from.present[j];
        out.mean[d] = from.mean[j];
        out.rows[d] = from.amplitudes(j).data();
      }
      power[c] = dof_powers(out);
    }
  }
  std::vector<const ClipSpectrum*> spectra;
  for (const ClipSpectrum& sp : view->spectra) spectra.push_back(&sp);
  // Each pair's posture is summed into its group and dropped, as the database's own:
  // T² pairs per action are never held.
  const bool ratios = built_.ac != AcPolicy::eq5;
  view->groups = group_pairs(
      spectra, pair_indices(),
      [&](std::size_t k, StyleDelta& scratch) -> const StyleDelta& {
        const StylePair& p = pairs_[k];
        pair_posture(view->spectra[p.styled], power[p.styled], view->spectra[p.neutral], power[p.neutral], dofs,
                     ratio_prior, ratios, scratch);
        return scratch;
      },
      ratios);
  views_.push_back(view);
  return view;
}

}  // namespace stylefill::transfer
