#pragma once
// Loading a corpus's clips as a style library: the bridge from corpus/ (SQLite) to
// transfer/ (StyleDb). Captured clips only: generated clips never teach a style.

#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::enhance {

// Skeletons are compatible for transfer when they have the same joints, parents and
// channel layouts: DOFs then mean the same thing; bone lengths and End Sites may
// differ (the output keeps the target's). This is that identity, as a hash.
std::string topology_key(const motion::Skeleton& skeleton);

// A captured clip as stored: its record and its channels.
struct CapturedClip {
  corpus::ClipRecord record;
  motion::Animation animation;
};

// Every captured clip of the corpus, in id order.
Result<std::vector<CapturedClip>> load_captured(const corpus::Corpus& corpus);

// The clips `keep` accepts (all when empty), decomposed into DOFs with `settings`
// around one rotation reference per topology: the mean of the kept clips only, so a
// clip left out (an evaluation's held-out clip) influences nothing. In input order;
// LibraryClip::skeleton is the topology key. `source` names the corpus in errors.
Result<std::vector<transfer::LibraryClip>> build_library(std::span<const CapturedClip> clips,
                                                         const motion::MotionSettings& settings,
                                                         const std::function<bool(std::int64_t)>& keep,
                                                         const std::string& source);

// build_library of every captured clip of `corpus`.
Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings);

// The corpus's neutral style (the stored one or the default).
Result<std::string> neutral_style_of(const corpus::Corpus& corpus);

}  // namespace stylefill::enhance
