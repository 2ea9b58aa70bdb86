#pragma once
// Synthesizing clips of one style: the one code path that `enhance` and `eval` share,
// so that "evaluated exactly as enhance fills" holds by construction. A synthesizer
// owns the style database, the FFT plans and one Workspace per thread, all made before
// the parallel region; run() stylizes a batch of targets in parallel.

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stylefill/transfer/pipeline.hpp"
#include "stylefill/transfer/spectrum_cache.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::library {

class StyleSynthesizer {
 public:
  // Builds the database for `style` from `clips` (one skeleton topology; any styles)
  // and prepares plans for every length in `target_frames`. `threads` workspaces
  // (omp_get_max_threads() when 0). `plans`, if given, is shared with other
  // synthesizers built one after another (a fill plans each clip length once); none of
  // them may be built while another runs. `spectra`, if given, shares the neutral
  // clips' spectra between them (transfer::SpectrumCache). Clips may bring their spectra
  // instead of their DOFs (transfer::keep_spectra): run() then refuses a target on DOFs
  // they do not hold (StyleDb::serves).
  static Result<std::unique_ptr<StyleSynthesizer>> build(std::vector<transfer::LibraryClip> clips,
                                                         const std::string& neutral, const std::string& style,
                                                         const transfer::TransferSettings& settings,
                                                         std::span<const int> target_frames, int threads = 0,
                                                         std::shared_ptr<spectral::FftPlans> plans = nullptr,
                                                         transfer::SpectrumCache* spectra = nullptr);

  // Stylizes every target (the largest first, results in input order). `on_result`,
  // if set, runs on the worker thread right after clip i is done (encode, hash).
  // Targets must have lengths given to build(). Inside an enclosing parallel region
  // the loop runs on the calling thread. One caller at a time (the workspaces are shared).
  std::vector<Result<transfer::ClipResult>> run(
      std::span<const motion::Animation> targets,
      const std::function<void(int, const transfer::ClipResult&)>& on_result = {}) const;
  // The same for targets prepared once (transfer::prepare_target with db().reference()),
  // for a fill that stylizes each neutral clip in many styles. Core's blends are made up
  // to kBlendChunk targets at a time (transfer::blend_core: the same bits as one by one).
  // (when the database's neutral amplitudes pass kBlendChunkBytes: below, they stay in
  // cache from one target to the next, and one target at a time balances the threads).
  static constexpr int kBlendChunk = 8;
  static constexpr std::size_t kBlendChunkBytes = std::size_t{8} << 20;
  // The threshold above, for a test that chunks a small database (no bit changes).
  void set_blend_chunk_bytes(std::size_t bytes) { blend_chunk_bytes_ = bytes; }
  std::vector<Result<transfer::ClipResult>> run(
      std::span<const transfer::PreparedTarget* const> targets,
      const std::function<void(int, const transfer::ClipResult&)>& on_result = {}) const;

  // The database's actions by whole-clip skeletal-power distance to `target` (decomposed
  // with db().reference(), its length given to build()), nearest first (Table 1).
  std::vector<std::pair<std::string, double>> action_distances(const motion::Motion& target) const;

  const transfer::StyleDb& db() const { return *db_; }
  const std::shared_ptr<const transfer::StyleDb>& db_ptr() const { return db_; }
  const transfer::TransferSettings& settings() const { return settings_; }

 private:
  StyleSynthesizer() = default;
  std::shared_ptr<const transfer::StyleDb> db_;
  transfer::TransferSettings settings_;
  std::shared_ptr<spectral::FftPlans> plans_;
  mutable std::vector<std::unique_ptr<transfer::Workspace>> workspaces_;
  std::size_t blend_chunk_bytes_ = kBlendChunkBytes;
  std::size_t neutral_bytes_ = 0;  // of the database's neutral amplitudes
};

}  // namespace stylefill::library
