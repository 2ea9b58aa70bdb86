#include <algorithm>
#include <optional>

#include "stylefill/transfer/style_db.hpp"

namespace stylefill::transfer {

std::shared_ptr<const LayoutView> StyleDb::on_layout(const motion::Motion& target, double ratio_prior,
                                                     const spectral::FftPlans& plans) const {
  std::lock_guard<std::mutex> lock(views_mutex_);
  for (const auto& v : views_)
    if (v->dofs == target.dofs && (!v->groups.ratios || v->ratio_prior == ratio_prior)) return v;
  auto view = std::make_shared<LayoutView>();
  view->dofs = target.dofs;
  view->ratio_prior = ratio_prior;
  const int D = target.dof_count();
  // Per DOF of the target: its row in the layout, or in `missing` (the DOFs the layout
  // lacks, spectra computed clip by clip on them alone: clip_spectrum is per DOF).
  std::vector<int> row(D, -1), missing_row(D, -1);
  std::vector<motion::DofInfo> missing;
  for (int d = 0; d < D; ++d) {
    const auto it = std::find(layout_.begin(), layout_.end(), target.dofs[d]);
    if (it != layout_.end()) {
      row[d] = static_cast<int>(it - layout_.begin());
    } else {
      missing_row[d] = static_cast<int>(missing.size());
      missing.push_back(target.dofs[d]);
    }
  }
  view->spectra.resize(clips_.size());
  std::vector<std::vector<double>> power(clips_.size());
  const int C = static_cast<int>(clips_.size());
#pragma omp parallel
  {
    std::optional<spectral::FftScratch> scratch;  // per thread
    if (!missing.empty()) scratch.emplace(plans.max_length());
#pragma omp for schedule(dynamic, 8)
    for (int c = 0; c < C; ++c) {
      const ClipSpectrum& base = *spectra_[c];
      const ClipSpectrum extra =
          missing.empty() ? ClipSpectrum{} : clip_spectrum(*clips_[c].motion, missing, plans, *scratch, false);
      ClipSpectrum& out = view->spectra[c];
      out.n = base.n;
      out.bins = base.bins;
      out.fs = base.fs;
      out.present.assign(D, 0);
      out.mean.assign(D, 0.0);
      out.R.assign(static_cast<std::size_t>(D) * out.bins, 0.0);
      for (int d = 0; d < D; ++d) {
        const ClipSpectrum& from = row[d] >= 0 ? base : extra;
        const int j = row[d] >= 0 ? row[d] : missing_row[d];
        out.present[d] = from.present[j];
        out.mean[d] = from.mean[j];
        const auto R = from.amplitudes(j);
        std::copy(R.begin(), R.end(), out.R.begin() + static_cast<std::ptrdiff_t>(d) * out.bins);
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
        pair_posture(view->spectra[p.styled], power[p.styled], view->spectra[p.neutral], power[p.neutral], target.dofs,
                     ratio_prior, ratios, scratch);
        return scratch;
      },
      ratios);
  views_.push_back(view);
  return view;
}

}  // namespace stylefill::transfer
