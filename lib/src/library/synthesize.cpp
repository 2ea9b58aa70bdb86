#include "stylefill/library/synthesize.hpp"

#include <omp.h>

#include <algorithm>
#include <numeric>
#include <optional>

namespace stylefill::library {

Result<std::unique_ptr<StyleSynthesizer>> StyleSynthesizer::build(std::vector<transfer::LibraryClip> clips,
                                                                  const std::string& neutral, const std::string& style,
                                                                  const transfer::TransferSettings& settings,
                                                                  std::span<const int> target_frames, int threads,
                                                                  std::shared_ptr<spectral::FftPlans> plans,
                                                                  transfer::SpectrumCache* spectra) {
  std::unique_ptr<StyleSynthesizer> s(new StyleSynthesizer());
  s->settings_ = settings;
  s->plans_ = plans ? std::move(plans) : std::make_shared<spectral::FftPlans>();
  SF_ASSIGN(s->db_, transfer::StyleDb::build(std::move(clips), neutral, style, settings, *s->plans_, spectra));
  for (int n : target_frames) s->plans_->prepare(n);
  for (std::size_t c = 0; c < s->db_->clips().size(); ++c)
    if (s->db_->clips()[c].style == neutral)
      s->neutral_bytes_ += s->db_->clip_spectrum_of(static_cast<int>(c)).R.size() * sizeof(double);
  const int n = threads > 0 ? threads : omp_get_max_threads();
  for (int t = 0; t < n; ++t)
    s->workspaces_.push_back(std::make_unique<transfer::Workspace>(*s->db_, *s->plans_, s->settings_));
  return s;
}

namespace {

// Stylizes targets 0..n-1 (frames(i) long) with stylize(i, workspace): longest first, on
// the synthesizer's threads unless already inside a parallel region.
template <class Frames, class Stylize>
std::vector<Result<transfer::ClipResult>> run_batch(int n, int threads, Frames frames, Stylize stylize,
                                                    const std::function<void(int, const transfer::ClipResult&)>& on_result,
                                                    const std::vector<std::unique_ptr<transfer::Workspace>>& workspaces) {
  std::vector<std::optional<Result<transfer::ClipResult>>> results(n);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  // Longest-processing-time order, so threads finish together.
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return frames(a) > frames(b); });
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (!omp_in_parallel())
  for (int k = 0; k < n; ++k) {
    const int i = order[k];
    results[i] = stylize(i, *workspaces[omp_get_thread_num()]);
    if (on_result && results[i]->ok()) on_result(i, **results[i]);
  }
  std::vector<Result<transfer::ClipResult>> out;
  out.reserve(n);
  for (auto& r : results) out.push_back(std::move(*r));
  return out;
}

}  // namespace

std::vector<Result<transfer::ClipResult>> StyleSynthesizer::run(
    std::span<const transfer::PreparedTarget* const> targets,
    const std::function<void(int, const transfer::ClipResult&)>& on_result) const {
  const bool blend =
      !transfer::uses_windows(settings_.method) && settings_.selection == transfer::SourceSelection::blend;
  // A database whose neutral amplitudes pass blend_chunk_bytes_ is large: its blends pay
  // for chunks (below: they stay in cache from one target to the next otherwise), and a
  // view of it on another DOF layout (StyleDb::on_layout, once per layout) is made here,
  // before the parallel region, on every thread instead of one while the others wait.
  const bool large = neutral_bytes_ > blend_chunk_bytes_;
  if (blend && large)
    for (const transfer::PreparedTarget* t : targets)
      if (t->motion->dofs != db_->layout())
        (void)db_->on_layout(t->motion->dofs, settings_.ratio_prior, *plans_);
  // A job the database refuses goes one by one, and each target reports the refusal.
  if (!blend || settings_.method != transfer::Method::core || !db_->check_settings(settings_).ok())
    return run_batch(
        static_cast<int>(targets.size()), static_cast<int>(workspaces_.size()),
        [&](int i) { return targets[i]->frame_count; },
        [&](int i, transfer::Workspace& ws) { return transfer::stylize_clip(*targets[i], *db_, settings_, *plans_, ws); },
        on_result, workspaces_);
  // Core with the blend reads every neutral clip of the database per target: the targets
  // go in chunks, longest first, whose blends are made at once (blend_core reads each
  // clip once for the chunk and gives every target the bits it gets alone).
  // A target on DOFs the database does not serve (StyleDb::serves) is refused.
  const int n = static_cast<int>(targets.size());
  std::vector<std::optional<Result<transfer::ClipResult>>> results(n);
  std::vector<int> order;
  for (int i = 0; i < n; ++i) {
    if (Status st = db_->check_dofs(targets[i]->motion->dofs); !st.ok())
      results[i] = st.take_error();
    else
      order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return targets[a]->frame_count > targets[b]->frame_count; });
  const int served = static_cast<int>(order.size());
  // Chunks of up to kBlendChunk, so that every thread gets some.
  const int threads = static_cast<int>(workspaces_.size());
  const int chunk = large ? std::clamp(served / (2 * threads), 1, kBlendChunk) : 1;
  const int chunks = (served + chunk - 1) / chunk;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (!omp_in_parallel())
  for (int c = 0; c < chunks; ++c) {
    transfer::Workspace& ws = *workspaces_[omp_get_thread_num()];
    const int k0 = c * chunk, k1 = std::min(served, k0 + chunk);
    std::vector<const motion::Motion*> motions;
    std::vector<const transfer::ClipSpectrum*> own;
    for (int k = k0; k < k1; ++k) {
      const transfer::PreparedTarget& t = *targets[order[k]];
      motions.push_back(t.motion.get());
      // A spectrum of another shape is refused by stylize(); the blend does not read it.
      const bool fits = t.spectrum && t.spectrum->fits(t.frame_count, t.motion->dofs.size());
      own.push_back(fits ? t.spectrum.get() : nullptr);
    }
    const std::vector<transfer::CoreBlend> blends =
        transfer::blend_core(motions, own, *db_, settings_, *plans_, *plans_, ws);
    for (int k = k0; k < k1; ++k) {
      const int i = order[k];
      results[i] = transfer::stylize_clip(*targets[i], *db_, settings_, *plans_, ws, &blends[k - k0]);
      if (on_result && results[i]->ok()) on_result(i, **results[i]);
    }
  }
  std::vector<Result<transfer::ClipResult>> out;
  out.reserve(n);
  for (auto& r : results) out.push_back(std::move(*r));
  return out;
}

std::vector<Result<transfer::ClipResult>> StyleSynthesizer::run(
    std::span<const motion::Animation> targets,
    const std::function<void(int, const transfer::ClipResult&)>& on_result) const {
  return run_batch(
      static_cast<int>(targets.size()), static_cast<int>(workspaces_.size()),
      [&](int i) { return targets[i].frame_count; },
      [&](int i, transfer::Workspace& ws) { return transfer::stylize_clip(targets[i], *db_, settings_, *plans_, ws); },
      on_result, workspaces_);
}

std::vector<std::pair<std::string, double>> StyleSynthesizer::action_distances(const motion::Motion& target) const {
  return db_->action_distances(db_->clip_power(target, *plans_, workspaces_.front()->fft));
}

}  // namespace stylefill::library
