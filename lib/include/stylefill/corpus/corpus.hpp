#pragma once
// A corpus: labelled BVH clips in one SQLite file (schemas/corpus.sql). Opening
// sets WAL mode, foreign keys and a 5 s busy timeout, creates or migrates the
// schema as the mode allows, and refuses files that are not ours. Every write is
// one IMMEDIATE transaction, so a crash or a concurrent reader never sees half a clip.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "stylefill/corpus/labels.hpp"
#include "stylefill/corpus/sqlite.hpp"
#include "stylefill/motion/animation.hpp"

namespace stylefill::corpus {

enum class OpenMode {
  create,      // create the file and schema if missing; migrate an older schema
  read_write,  // the file must exist; migrate an older schema
  read_only,   // the file must exist at the current version; never written (SQLITE_OPEN_READONLY)
};

// Captured clips come from mocap files; generated ones from style transfer.
enum class Origin { captured, generated };
std::string_view origin_name(Origin o);
std::optional<Origin> parse_origin(std::string_view s);

// The neutral style of a corpus that never had one set.
inline constexpr std::string_view kDefaultNeutralStyle = "neutral";

// One clip's row, without its frames.
struct ClipRecord {
  std::int64_t id = 0;
  std::string name, action, style, take;
  std::int64_t skeleton_id = 0;
  std::string skeleton_hash;
  double frame_time = 0.0;  // seconds per frame
  double fps = 0.0;
  int frame_count = 0;
  int channel_count = 0;
  std::string hash;         // content hash (corpus/encoding.hpp)
  Origin origin = Origin::captured;
  std::optional<std::string> source_path;
  std::string created_at;   // ISO-8601 UTC
  std::optional<std::int64_t> job_id;

  double duration() const { return frame_time * frame_count; }
};

// The order fills and evaluations read captured clips in: by name, then action, style
// and take (unique per clip), bytewise. A function of the clips alone, unlike ids, so a
// corpus imported in another order sums, blends and fills in the same order, to the bit.
bool canonical_less(const ClipRecord& a, const ClipRecord& b);
void sort_canonical(std::vector<ClipRecord>& clips);

// A stored skeleton's facts.
struct SkeletonRecord {
  std::int64_t id = 0;
  std::string hash;
  int joint_count = 0;
  int channel_count = 0;
};

// A clip to insert. `animation` is not owned and must outlive the call.
struct NewClip {
  const motion::Animation* animation = nullptr;
  ClipLabels labels;
  Origin origin = Origin::captured;
  std::string source_path;                 // "" stores NULL
  std::optional<nlohmann::json> provenance;  // for generated clips
  // Or the document already as JSON text (enhance::ProvenanceWriter), stored as given;
  // set at most one of the two.
  std::optional<std::string> provenance_text;
  std::optional<std::int64_t> job_id;
  // Optional, for writers that encode in parallel: the frames blob (encode_frames) and
  // content hash of `animation`, computed beforehand. They must be exactly what
  // encode_frames/content_hash give (load_animation re-checks the hash on every read).
  const std::vector<unsigned char>* frames_blob = nullptr;
  std::optional<std::string> content_hash;
  // A captured clip whose (action, style, take) already belongs to a captured clip of
  // other content replaces that clip (deleted in the same transaction, its cached
  // analyses with it) instead of being refused. Generated clips derived from it stay,
  // and are stale (enhance/staleness.hpp).
  bool replace = false;
};

// What an insert did: a new row, or nothing because the same content is already
// stored (then clip_id is the existing clip).
struct InsertOutcome {
  std::int64_t clip_id = 0;
  bool duplicate = false;
  std::string hash;
  std::int64_t replaced = 0;  // NewClip::replace: the captured clip it replaced, or 0
  // "clip N" or "duplicate of clip N (same content hash)".
  std::string describe() const;
};

// A clip's frames as stored, read but neither checked nor decoded: for loaders that
// read on the connection's thread and check and decode on many (decode() touches no
// database, so it is thread safe).
struct StoredFrames {
  std::int64_t clip_id = 0;
  motion::SkeletonPtr skeleton;
  double frame_time = 0.0;
  int frame_count = 0;
  int channel_count = 0;
  std::vector<unsigned char> blob;
  std::string hash, skeleton_hash;  // the stored content hash and the skeleton's
  std::string database;             // the corpus path, for errors
  // Re-computes the content hash: it must match the stored one (a damaged file fails).
  Status check() const;
  // check(), then decodes.
  Result<motion::Animation> decode() const;
};

// Refuses a corpus file that is not a whole number of its pages (cut short, or written
// to outside SQLite), naming it; no verdict while its -wal holds frames (the tail may be
// an unfinished checkpoint that SQLite completes from the WAL). Writers run it with
// quick_check on open; `stylefill verify` runs it too.
Status check_whole_pages(const sql::Database& db);

// Which clips list_clips returns; unset fields match everything.
struct ClipFilter {
  std::optional<std::string> action, style;
  std::optional<Origin> origin;
};

class Corpus {
 public:
  // Opens or creates a corpus. Errors name the file: missing (read_write/read_only),
  // "not a stylefill corpus: file is not a database", a foreign SQLite file, a
  // newer schema version, or a failed integrity check (read_write).
  static Result<Corpus> open(const std::string& path, OpenMode mode);

  const std::string& path() const { return db_.path(); }
  OpenMode mode() const { return mode_; }
  // The schema version of the open file: kSchemaVersion once opened for writing (open
  // migrates), possibly kOldestReadableVersion when opened read_only.
  int schema_version() const { return schema_version_; }
  // Whether the file has the analysis cache's tables (schema version 2 or later).
  bool has_analysis_cache() const { return schema_version_ >= 2; }

  // Inserts one clip in its own transaction. A clip whose content hash is present is
  // a duplicate (not an error); the same labels (action, style, take) or export name
  // (action, style, name) with other content is a conflict naming the stored clip.
  Result<InsertOutcome> insert_clip(const NewClip& clip);
  // All or nothing: one transaction for every clip; the first failure rolls back all.
  Result<std::vector<InsertOutcome>> insert_clips(std::span<const NewClip> clips);
  // One clip inside the caller's transaction `tx` (begun on database()), for a writer that
  // commits more than clips at once (a merge of shards: job record, deletes, clips).
  Result<InsertOutcome> insert_clip_in(const sql::Transaction& tx, const NewClip& clip);

  // Clips in id order.
  Result<std::vector<ClipRecord>> list_clips(const ClipFilter& filter = {}) const;
  Result<ClipRecord> clip(std::int64_t id) const;  // not_found for an unknown id
  Result<std::int64_t> clip_count() const;
  Result<std::optional<nlohmann::json>> provenance(std::int64_t clip_id) const;
  // One member of every provenance document, by clip id: SQLite's json_extract at
  // `path` (e.g. "$.inputs"), as JSON text for an object, "" where it is absent. Reads
  // no document into memory whole.
  Result<std::map<std::int64_t, std::string>> provenance_member(std::string_view path) const;
  Result<SkeletonRecord> skeleton(std::int64_t skeleton_id) const;

  // The clip's animation. Skeletons are cached per id, so clips of one skeleton share
  // one SkeletonPtr. The content hash is re-computed and must match the stored one.
  Result<motion::Animation> load_animation(std::int64_t clip_id) const;
  // The same in two steps: read here, StoredFrames::decode() on any thread.
  Result<StoredFrames> read_frames(std::int64_t clip_id) const;
  // A stored skeleton (ClipRecord::skeleton_id), cached per id: clips of one skeleton
  // share one SkeletonPtr.
  Result<motion::SkeletonPtr> load_skeleton(std::int64_t skeleton_id) const;

  // The neutral style stored in meta, or nullopt when none was set.
  Result<std::optional<std::string>> neutral_style() const;
  // Stores the neutral style (a label). Changing an existing different value is a
  // conflict unless `force`.
  Status set_neutral_style(std::string_view name, bool force);
  Result<std::optional<std::string>> meta(std::string_view key) const;

  // The connection, for modules that keep their own tables here (jobs).
  sql::Database& database() { return db_; }
  const sql::Database& database() const { return db_; }

 private:
  Corpus(sql::Database db, OpenMode mode) : db_(std::move(db)), mode_(mode) {}
  Status require_writable() const;
  Result<InsertOutcome> insert_in_transaction(const NewClip& clip);
  Result<std::int64_t> store_skeleton(const motion::Skeleton& skeleton, const std::string& text,
                                      const std::string& hash);

  sql::Database db_;
  OpenMode mode_;
  int schema_version_ = 0;
  mutable std::unordered_map<std::int64_t, motion::SkeletonPtr> skeletons_;
};

}  // namespace stylefill::corpus
