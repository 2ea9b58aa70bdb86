#include <omp.h>

#include <optional>

#include "stylefill/transfer/style_db.hpp"

namespace stylefill::transfer {

void keep_spectra(std::span<LibraryClip* const> clips, const SpectraLayouts& on, spectral::FftPlans& plans, int threads) {
  for (const LibraryClip* c : clips) plans.prepare(c->motion->frame_count);
  const auto shared = std::make_shared<const SpectraLayouts>(on);
  const int n = static_cast<int>(clips.size());
#pragma omp parallel num_threads(threads > 0 ? threads : omp_get_max_threads())
  {
    std::optional<spectral::FftScratch> scratch;  // per thread
#pragma omp for schedule(dynamic)
    for (int i = 0; i < n; ++i) {
      LibraryClip& c = *clips[i];
      const motion::Motion& m = *c.motion;
      if (!scratch) scratch.emplace(plans.max_length());
      // Without phases, as a database computes them (the same bits: clip_spectrum is per DOF).
      auto kept = std::make_shared<KeptSpectra>();
      kept->on = shared;
      kept->on_layout = clip_spectrum(m, on.layout, plans, *scratch, false);
      if (!on.extra.empty()) kept->extra = clip_spectrum(m, on.extra, plans, *scratch, false);
      auto shape = std::make_shared<motion::Motion>();
      shape->skeleton = m.skeleton;
      shape->frame_time = m.frame_time;
      shape->frame_count = m.frame_count;
      shape->settings = m.settings;
      shape->dofs = m.dofs;
      shape->reference = m.reference;
      c.motion = std::move(shape);
      c.spectra = std::move(kept);
    }
  }
}

}  // namespace stylefill::transfer
