#pragma once
// Provenance of a generated clip (schemas/provenance.schema.json), in W3C PROV's
// words where they fit: the clip is an `entity` that `wasGeneratedBy` an activity
// (tool, method, every parameter), `wasDerivedFrom` its neutral target clip, and
// `used` the source-style and reference-neutral clips with the largest shares (the
// summed blend weight of their pairs); `uses` sums up all of them. Everything but the
// `volatile` object (job id, time) is a function of the inputs, so regenerated
// provenance compares byte for byte.

#include <nlohmann/json.hpp>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "stylefill/enhance/staleness.hpp"
#include "stylefill/transfer/pipeline.hpp"
#include "stylefill/transfer/style_db.hpp"

namespace stylefill::enhance {

struct ProvenanceInput {
  std::string name, action, style, take, content_hash;  // the generated clip
  int frames = 0;
  double fps = 0;
  const transfer::LibraryClip* target = nullptr;  // the neutral clip stylized
  const transfer::StyleDb* db = nullptr;
  const transfer::ClipResult* result = nullptr;
  const transfer::TransferSettings* settings = nullptr;
  std::string corpus_digest;  // captured clips before the job
  int captured_clips = 0;
  FillInputs inputs;          // what the clip was made from, as digests (staleness.hpp)
  std::int64_t job_id = 0;
  std::string created_at;     // ISO-8601 UTC
  // enhance --refresh: the stale clip this one replaces ({clip_id, content_hash,
  // reasons}), recorded under `volatile`; null otherwise.
  nlohmann::json replaces;
};

nlohmann::json provenance_document(const ProvenanceInput& in);

// The provenance schema version stylefill writes (3: `used` lists the largest shares
// only, `uses` sums up all of them); versions 1 and 2 still read.
inline constexpr int kProvenanceVersion = 3;

// A clip of the style database with its share of one fill: the summed blend weights of
// the (neutral, styled) pairs it is in. Each role's shares sum to 1.
struct ClipUse {
  int clip = -1;        // index into StyleDb::clips()
  bool styled = false;  // source_style (else reference_neutral)
  double share = 0;     // in (0, 1]
};

// Every clip of `db` with a positive share in `result`, in database order.
std::vector<ClipUse> clip_uses(const transfer::StyleDb& db, const transfer::ClipResult& result);

// The rule for `used`: the largest shares (ties in database order) while fewer than
// kMaxListedUses are listed and either the listed hold less than kListedMass of the
// total or the next share is at least kMinListedShare; returned in database order, as
// indices into `uses`. A document's size then does not grow with the database.
inline constexpr std::size_t kMaxListedUses = 32;
inline constexpr double kListedMass = 0.999;
inline constexpr double kMinListedShare = 1e-4;
std::vector<std::size_t> listed_uses(std::span<const ClipUse> uses);

// SHA-256 of the complete weight vector: a line "content_hash role share" per use, in
// database order, the share as its shortest round-trip JSON number.
std::string uses_digest(const transfer::StyleDb& db, std::span<const ClipUse> uses);

// `used`'s entry for one use: the clip's id, labels and hash, role and share.
nlohmann::json use_json(const transfer::StyleDb& db, const ClipUse& use);

// The `uses` object: count (clips with a share), listed (entries in `used`),
// listed_share (their fraction of the total), digest (uses_digest) and by_action, per
// (action, role) the style, number of clips and summed share.
nlohmann::json uses_summary(const transfer::StyleDb& db, std::span<const ClipUse> uses,
                            std::span<const std::size_t> listed);

// Its `quality` object: foot skate of the input, the raw transfer and the cleaned output
// (skeleton heights per second), contacts, legs, the DOF change and the cleanup's foot
// lift. `stylefill transfer --json` prints the same object.
nlohmann::json quality_json(const transfer::ClipMetrics& m);

// The JSON text a corpus stores for a document: nlohmann's compact dump, invalid UTF-8
// replaced (as Corpus::insert_clip writes a NewClip's `provenance`).
std::string provenance_json_text(const nlohmann::json& doc);

// Provenance documents as text, for the many clips a fill makes from one style
// database: text(in, db) is provenance_json_text(provenance_document(in)), byte for
// byte, but each database clip's `used` entry is serialized once per database rather
// than once per generated clip (at 39 takes per cell a clip uses ~700 clips). Not
// thread safe: one per writer thread.
class ProvenanceWriter {
 public:
  // `db` is in.db's owner: a new database (or a freed one's address reused) rebuilds.
  std::string text(const ProvenanceInput& in, const std::shared_ptr<const transfer::StyleDb>& db);

 private:
  std::weak_ptr<const transfer::StyleDb> db_;
  std::vector<std::string> head_, tail_;  // per clip of db_: its entry before and after the share
};

// The document without its `volatile` part, for byte-for-byte comparisons.
nlohmann::json stable_part(const nlohmann::json& provenance);

// The clips a provenance document links to: the neutral clip it was derived from and
// every clip it lists as used, with role ("source_style", "reference_neutral") and share.
struct ProvenanceLinks {
  struct Use {
    std::int64_t id = 0;
    std::string role;
    double share = 0;
  };
  // A (action, style) group of used clips (version 3's uses.by_action).
  struct Group {
    std::string action, style, role;
    int clips = 0;
    double share = 0;
  };
  std::int64_t derived_from = 0;
  std::vector<Use> used;
  // Version 3: how many clips have a share (`used` lists the largest), the digest of
  // all of them, and their groups. Versions 1 and 2 list every clip: count is
  // used.size(), digest empty, groups empty.
  int count = 0;
  std::string digest;
  std::vector<Group> groups;
  // Whether `used` lists every clip with a share (always so before version 3).
  bool complete() const { return count == static_cast<int>(used.size()); }
  // The source_style clip with the largest share (the first on ties), or 0 when none.
  std::int64_t main_source() const;
};

// Reads the links strictly (versions 1 to 3): a missing key or a wrong type or range is a
// validation error naming `source` and the key's JSON pointer (e.g. "/used/3/share").
// Version 3's `uses` must agree with `used` (listed, count, by_action's clips); keys
// the links do not need are not inspected.
Result<ProvenanceLinks> read_provenance_links(const nlohmann::json& doc, const std::string& source);

// ISO-8601 UTC now, e.g. 2026-12-13T14:05:00Z.
std::string utc_now();

}  // namespace stylefill::enhance
