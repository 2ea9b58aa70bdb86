#pragma once
// A whole-corpus integrity check (`stylefill verify`): SQLite's full integrity_check
// (pages, free list, every index against its table) and every clip's frames against
// its content hash. A fill reads and checks only the frames it uses; a warm fill of a
// few cells reads few. This is the check of everything, for a CI step or after a copy.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"

namespace stylefill::corpus {

// One clip whose frames do not match its content hash.
struct DamagedClip {
  std::int64_t id = 0;
  std::string name;
};

struct VerifyReport {
  std::vector<std::string> integrity;  // integrity_check's findings (at most 20); empty when "ok"
  std::int64_t clips = 0, frames = 0;  // clips checked and their frames
  std::vector<DamagedClip> damaged;    // in id order
  bool ok() const { return integrity.empty() && damaged.empty(); }
};

// Reads every clip (captured and generated) in chunks: SQLite on the calling thread,
// the hashes on `threads` workers (0: OpenMP's default). Damage is a finding, not an
// error; an Error means the check itself could not run (e.g. SQLite cannot read a page
// it needs to list the clips). `progress`, if given, gets (clips done, clips in all).
Result<VerifyReport> verify(const Corpus& corpus, int threads = 0,
                            const std::function<void(std::int64_t, std::int64_t)>& progress = {});

}  // namespace stylefill::corpus
