#pragma once
// `inspect --explain`: a generated clip's complete list of used clips, recomputed from
// the corpus. Provenance lists only the largest shares (provenance.hpp); this stylizes
// the clip's target again with the settings its provenance records, lists every clip
// with a share, and checks the result against the stored document: the content hash,
// the digest of the complete weight vector, and the entries `used` lists. Read-only.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "stylefill/base/result.hpp"
#include "stylefill/corpus/corpus.hpp"

namespace stylefill::enhance {

// What explain_clip found: the complete list and the three checks against the document.
struct Explanation {
  std::int64_t clip = 0;
  std::string name;
  std::int64_t derived_from = 0;
  int version = 0;  // the document's schema_version
  int stored_listed = 0;  // entries its `used` lists
  nlohmann::json used;  // every clip with a share, in database order (provenance's `used` entries)
  nlohmann::json uses;  // their summary, recomputed (provenance's `uses`)
  // Each check: the recomputed value against the stored one.
  bool hash_matches = false;    // the clip's content hash
  bool digest_matches = false;  // uses.digest (a version 1 or 2 document has none: its complete `used` is compared)
  bool listed_matches = false;  // the entries `used` lists (ids left out: they follow the import history)
  bool ok() const { return hash_matches && digest_matches && listed_matches; }
};

// Recomputes generated clip `id` of `corpus` with `threads` workers (0: OpenMP's
// default). Errors: not a generated clip, provenance missing or damaged (naming the
// JSON pointer), the clip stale (its inputs changed), settings it records that this
// build cannot reproduce. A mismatch is not an error: the checks say it.
Result<Explanation> explain_clip(corpus::Corpus& corpus, std::int64_t id, int threads = 0);

}  // namespace stylefill::enhance
