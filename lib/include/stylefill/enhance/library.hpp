#pragma once
// Loading a corpus's clips as a style library: the bridge from corpus/ (SQLite) to
// transfer/ (StyleDb). Captured clips only: generated clips never teach a style.

#include <map>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::enhance {

// Skeletons are compatible for transfer when they have the same joints, parents and
// channel layouts: DOFs then mean the same thing; bone lengths and End Sites may
// differ (the output keeps the target's). This is that identity, as a hash.
std::string topology_key(const motion::Skeleton& skeleton);

// Every captured clip, decomposed into DOFs with `settings` around one rotation
// reference per topology (the mean of its captured clips), in id order.
// LibraryClip::skeleton is the topology key.
Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings);

// The corpus's neutral style (the stored one or the default).
Result<std::string> neutral_style_of(const corpus::Corpus& corpus);

}  // namespace stylefill::enhance
