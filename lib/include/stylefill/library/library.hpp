#pragma once
// Loading a corpus's clips as a style library: the bridge from corpus/ (SQLite) to
// transfer/ (StyleDb). Captured clips only: generated clips never teach a style.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/library/analysis_cache.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::library {

// Skeletons are compatible for transfer when they have the same joints, parents and
// channel layouts: DOFs then mean the same thing; bone lengths and End Sites may
// differ (the output keeps the target's). This is that identity, as a hash.
std::string topology_key(const motion::Skeleton& skeleton);

// A captured clip as stored: its record and its channels.
struct CapturedClip {
  corpus::ClipRecord record;
  motion::Animation animation;
};

// Every captured clip of the corpus, in canonical order (corpus::canonical_less).
Result<std::vector<CapturedClip>> load_captured(const corpus::Corpus& corpus);

// The clips a topology's rotation reference averages, from its `members` (indices, in
// order): its `neutral` clips, or all of them when it has none (no fill can use such a
// topology). Neutral only, so that a styled clip added or replaced moves no reference
// and stales only its own style's fills.
std::vector<std::size_t> reference_members(std::span<const std::size_t> members,
                                           const std::function<const std::string&(std::size_t)>& style_of,
                                           const std::string& neutral);

// The clips `keep` accepts (all when empty), decomposed into DOFs with `settings`
// around one rotation reference per topology: the mean of the kept clips' reference
// members only, so a clip left out (an evaluation's held-out clip) influences nothing.
// In input order; LibraryClip::skeleton is the topology key. `source` names the corpus
// in errors.
Result<std::vector<transfer::LibraryClip>> build_library(std::span<const CapturedClip> clips,
                                                         const motion::MotionSettings& settings,
                                                         const std::string& neutral,
                                                         const std::function<bool(std::int64_t)>& keep,
                                                         const std::string& source);

// The captured clips of a corpus for a fill, in canonical order, decomposed in stages so
// that memory follows the work, not the corpus. Without the analysis cache, open() reads
// each topology's reference members once (in chunks: SQLite on the calling thread, hash
// checks and decoding in parallel) to build the rotation references, and decomposes the
// neutral clips, which every style uses. load(style) decomposes that style's clips;
// release(style) drops them. The numbers are those of build_library over every captured
// clip. When the clips open() reads take at most `keep_bytes` of channels, it keeps them,
// so that decomposing them reads and checks nothing again (Bandai-1's neutral clips are
// read once); a kept clip's channels go once it is decomposed. A larger corpus keeps
// none: memory stays bounded by the work, and those clips are read twice.
// With the analysis cache (analysis_cache.hpp), open() reads (and checks) only the clips
// imported since the cached reference sums (none on a rerun); a clip whose DOFs are
// cached is neither read nor decomposed, and every clip decomposed is read and checked. What
// was computed is staged for take_cache_rows(): the sums whenever they changed, the DOFs
// once a fill finds the clips as the previous one left them. The Motions are the same
// bits either way.
class StagedLibrary {
 public:
  static constexpr std::size_t kDefaultKeepBytes = std::size_t{64} << 20;
  static Result<std::unique_ptr<StagedLibrary>> open(const corpus::Corpus& corpus,
                                                     const motion::MotionSettings& settings,
                                                     const std::string& neutral, CacheMode cache = CacheMode::off,
                                                     std::size_t keep_bytes = kDefaultKeepBytes);
  // Every captured clip in canonical order; `motion` is set for neutral clips and loaded
  // styles (a shape only, with `spectra`, where load's on_decomposed kept spectra).
  const std::vector<transfer::LibraryClip>& clips() const { return clips_; }
  // Decomposes the style's clips. `on_decomposed`, if given, gets each chunk of them as
  // soon as it is decomposed (on this thread), to replace their DOFs by what it keeps
  // (transfer::keep_spectra), so that the style's DOFs are never all held at once.
  using OnDecomposed = std::function<void(std::span<transfer::LibraryClip* const>)>;
  Status load(const std::string& style, const OnDecomposed& on_decomposed = {});
  void release(const std::string& style);
  // Clips whose channels open() kept and no load() has decomposed yet.
  std::size_t kept_clips() const;
  // Every clip (the eager library of load_library).
  Status load_all();
  // The cache rows computed since the last call (CacheMode::read_write only), for
  // write_cache_rows, and what the cache gave so far.
  std::vector<CacheRow> take_cache_rows() { return cache_ ? cache_->take_staged() : std::vector<CacheRow>{}; }
  CacheCounts cache_counts() const { return cache_ ? cache_->counts() : CacheCounts{}; }

 private:
  StagedLibrary() = default;
  Status decompose_where(const std::function<bool(const transfer::LibraryClip&)>& which,
                         const OnDecomposed& on_decomposed = {});
  const corpus::Corpus* corpus_ = nullptr;
  motion::MotionSettings settings_;
  std::string neutral_;
  std::vector<transfer::LibraryClip> clips_;
  struct Record {  // per clip: what its cached DOFs must agree with
    std::int64_t skeleton_id = 0;
    int frame_count = 0;
    double frame_time = 0.0;
  };
  std::vector<Record> records_;
  std::vector<std::optional<motion::Animation>> kept_;  // per clip: channels read by open(), until decomposed
  std::map<std::string, motion::RotationReferencePtr> references_;  // by topology key
  std::optional<AnalysisCache> cache_;
  std::map<std::string, std::string> reference_keys_;  // by topology: dofs_key_prefix
  std::set<std::string> admit_dofs_;  // topologies whose DOF rows are stored (open())
};

// Every captured clip of `corpus`, decomposed (StagedLibrary::load_all); reads the
// analysis cache unless `cache` is off, never writes it.
Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings,
                                                        CacheMode cache = CacheMode::read);

// The corpus's neutral style (the stored one or the default).
Result<std::string> neutral_style_of(const corpus::Corpus& corpus);

}  // namespace stylefill::library
