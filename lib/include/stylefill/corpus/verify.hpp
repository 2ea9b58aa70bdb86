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

// One clip whose frames do not match its content hash, or cannot be read at all.
struct DamagedClip {
  std::int64_t id = 0;
  std::string name;
  std::string reason;  // what reading or checking it said
};

struct VerifyReport {
  std::vector<std::string> integrity;  // the whole-pages check's and integrity_check's findings
                                       // (at most 20 of the latter); empty when "ok"
  std::string listing_error;           // set when the clips could not be listed (none checked)
  std::int64_t clips = 0, frames = 0;  // clips checked and their frames
  std::vector<DamagedClip> damaged;    // in id order
  bool ok() const { return integrity.empty() && damaged.empty() && listing_error.empty(); }
};

// In one read snapshot (a fill may run beside it): the whole-pages check, integrity_check,
// then every clip (captured and generated) in chunks: SQLite on the calling thread, the
// hashes on `threads` workers (0: OpenMP's default). Damage is a finding, not an error:
// a clip that cannot be read is named with the reason and the others are still checked;
// if the clips cannot be listed, that is `listing_error`. An Error means the check could
// not start (no snapshot). `progress`, if given, gets (clips done, clips in all).
Result<VerifyReport> verify(const Corpus& corpus, int threads = 0,
                            const std::function<void(std::int64_t, std::int64_t)>& progress = {});

}  // namespace stylefill::corpus
