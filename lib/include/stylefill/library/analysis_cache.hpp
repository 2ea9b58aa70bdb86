#pragma once
// The persistent analysis cache (schema version 2, schemas/corpus-v2.sql): each
// captured clip's decomposed DOFs and each skeleton topology's rotation-reference sums,
// kept in the corpus so that a later fill, a --regenerate, a plan or a report skips
// reading, decoding and decomposing what has not changed (a row is keyed by its clip's
// content hash; frames that are read are checked against it). It is derived data: a row is used only
// when its key (everything the analysis read: tool version, settings, the reference's
// bits) and its checksum match; anything else is recomputed and replaced. A fill writes
// the same bytes with the cache, without it, and with a damaged one.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/motion/motion.hpp"

namespace stylefill::library {

// What a run does with the cache. `read` never writes (a plan, a dry run, a shard);
// `read_write` also stores what it computed (a fill or an import holding the corpus
// lock). A corpus without the cache's tables (schema version 1, opened read-only)
// behaves as `off`.
enum class CacheMode { off, read, read_write };

// What one run found: rows used, rows computed (absent, stale or damaged), rows staged
// for writing, and the clips read to build rotation references against those whose
// sums came from the cache.
struct CacheCounts {
  int dofs_hits = 0, dofs_computed = 0, dofs_stale = 0, dofs_damaged = 0, dofs_staged = 0;
  int reference_clips_read = 0, reference_clips_reused = 0;
};

// A row to write: analysis_cache (kind 'dofs') or analysis_reference.
struct CacheRow {
  std::int64_t clip_id = 0;  // dofs rows
  std::string topology;      // reference rows
  std::int64_t last_id = 0;
  std::int64_t clips = 0;
  std::string digest;
  std::string key;
  std::vector<unsigned char> payload;
  std::string checksum;  // SHA-256 of payload
};

// The rotation-reference sums of one topology as cached: the builder's state after its
// `clips` captured clips with id <= last_id, whose (id, content hash) list hashes to
// `digest` (reference_digest).
struct CachedReference {
  std::int64_t last_id = 0;
  std::int64_t clips = 0;
  std::string digest;
  motion::RotationReferenceBuilder::State state;
  // Written by an import (ImportReferences), not yet by a fill: the next fill uses the
  // sums but stores no DOF rows (the clips may change again before a fill sees them twice).
  bool from_import = false;
};

// What a clip's DOF payload must agree with: the clip's skeleton, frame count and time
// (its corpus record), the run's motion settings and the rotation reference it is for.
struct MotionHeader {
  motion::SkeletonPtr skeleton;
  int frame_count = 0;
  double frame_time = 0.0;
  motion::MotionSettings settings;
  motion::RotationReferencePtr reference;
};

// Binary codecs (little-endian, versioned). decode_motion refuses a payload whose frame
// count, frame time or settings differ from `expected` (bit for bit), or that fails
// motion::validate; it gives the Motion the skeleton, and the reference when the Motion
// has log-map DOFs, as decompose does (neither is stored).
std::vector<unsigned char> encode_motion(const motion::Motion& m);
Result<motion::Motion> decode_motion(std::span<const unsigned char> bytes, const MotionHeader& expected);
std::vector<unsigned char> encode_reference_state(const motion::RotationReferenceBuilder::State& s);
Result<motion::RotationReferenceBuilder::State> decode_reference_state(std::span<const unsigned char> bytes);

// The key of a clip's DOFs: SHA-256 of the clip's content hash and a prefix, itself the
// SHA-256 of the tool stamp (version, source state, compiler, target), the motion
// settings and the reference's bits (null: none), computed once per reference.
std::string dofs_key_prefix(const motion::MotionSettings& settings, const motion::RotationReference* reference);
std::string dofs_key(std::string_view clip_hash, std::string_view prefix);
// The key of the reference rows: the tool version (the sums depend on the code only),
// and whether an import or a fill wrote the row.
std::string reference_key(bool from_import = false);
// SHA-256 of a topology's reference members, "id hash\n" per clip in canonical order.
std::string reference_digest(std::span<const std::pair<std::int64_t, std::string>> id_hash);

// Reads rows (for every mode but off) and counts what it finds. Not thread-safe: one
// caller at a time, like the corpus connection's readers.
class AnalysisCache {
 public:
  AnalysisCache(const corpus::Corpus& corpus, CacheMode mode);
  CacheMode mode() const { return mode_; }
  bool writes() const { return mode_ == CacheMode::read_write; }

  // The stored row of clip `id`'s DOFs when its key is `key`; nullopt when absent or
  // stale (counted computed, and stale). The caller checks the row (verify(), decode,
  // in parallel) and counts it with note_hit() or note_damaged().
  Result<std::optional<CacheRow>> find_dofs(std::int64_t id, const std::string& key);
  // The topology's cached sums when the row's key, checksum and codec all hold (a
  // damaged row reads as absent).
  Result<std::optional<CachedReference>> find_reference(const std::string& topology);

  static bool verify(const CacheRow& row);  // the payload's SHA-256 is the checksum
  static std::string checksum(std::span<const unsigned char> payload);  // SHA-256, hex
  void note_damaged() { ++counts_.dofs_damaged; ++counts_.dofs_computed; }
  void note_hit() { ++counts_.dofs_hits; }
  void note_reference(int read, int reused) {
    counts_.reference_clips_read += read;
    counts_.reference_clips_reused += reused;
  }

  // Rows to write later (write_cache_rows), when writes() holds; otherwise dropped.
  // `checksum` is checksum(payload), computed by the caller (in parallel).
  void stage_dofs(std::int64_t id, std::string key, std::vector<unsigned char> payload, std::string checksum);
  void stage_reference(const std::string& topology, const CachedReference& ref);
  std::vector<CacheRow> take_staged() { return std::exchange(staged_, {}); }
  const CacheCounts& counts() const { return counts_; }

 private:
  const corpus::Corpus* corpus_;
  CacheMode mode_;
  CacheCounts counts_;
  std::vector<CacheRow> staged_;
  std::optional<corpus::sql::Statement> find_dofs_;  // prepared once
};

// Writes `rows` in one transaction, replacing the rows they supersede. The caller holds
// the corpus's writer lock.
Status write_cache_rows(corpus::Corpus& corpus, std::span<const CacheRow> rows);

// What the cache holds (`stylefill cache --stats`).
struct CacheStats {
  std::int64_t dofs_rows = 0, dofs_bytes = 0;
  std::int64_t reference_rows = 0, reference_bytes = 0;
  std::int64_t captured_clips = 0;  // for "rows of how many clips"
};
Result<CacheStats> cache_stats(const corpus::Corpus& corpus);
// Drops every row (`stylefill cache --clear`); the caller holds the writer lock.
Status clear_cache(corpus::Corpus& corpus);

}  // namespace stylefill::library
