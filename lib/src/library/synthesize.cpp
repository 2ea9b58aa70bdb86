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
  return run_batch(
      static_cast<int>(targets.size()), static_cast<int>(workspaces_.size()),
      [&](int i) { return targets[i]->frame_count; },
      [&](int i, transfer::Workspace& ws) { return transfer::stylize_clip(*targets[i], *db_, settings_, *plans_, ws); },
      on_result, workspaces_);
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
