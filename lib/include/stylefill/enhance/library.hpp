#pragma once
// Loading a corpus's clips as a style library: the bridge from corpus/ (SQLite) to
// transfer/ (StyleDb). Captured clips only: generated clips never teach a style.

#include <map>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::enhance {

// Every captured clip, decomposed into DOFs with `settings`, in id order. Clips are
// loaded once and shared (LibraryClip::motion is a shared_ptr).
Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings);

// The corpus's neutral style (the stored one or the default).
Result<std::string> neutral_style_of(const corpus::Corpus& corpus);

}  // namespace stylefill::enhance
