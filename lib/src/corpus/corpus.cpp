#include "stylefill/corpus/corpus.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <tuple>

#include "stylefill/base/label.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/bvh/reader.hpp"
#include "stylefill/corpus/encoding.hpp"
#include "stylefill/corpus/schema.hpp"
#include "stylefill/motion/builder.hpp"

namespace stylefill::corpus {

namespace {

constexpr int kBusyTimeoutMs = 5000;

// Columns of a ClipRecord, in the order read_record expects.
constexpr std::string_view kRecordSelect =
    "SELECT c.id, c.name, c.action, c.style, c.take, c.skeleton_id, s.hash, c.frame_time, c.fps, "
    "c.frame_count, c.channel_count, c.hash, c.origin, c.source_path, c.created_at, c.job_id "
    "FROM clips c JOIN skeletons s ON s.id = c.skeleton_id ";

ClipRecord read_record(const sql::Statement& st) {
  ClipRecord r;
  r.id = st.column_int(0);
  r.name = st.column_text(1);
  r.action = st.column_text(2);
  r.style = st.column_text(3);
  r.take = st.column_text(4);
  r.skeleton_id = st.column_int(5);
  r.skeleton_hash = st.column_text(6);
  r.frame_time = st.column_double(7);
  r.fps = st.column_double(8);
  r.frame_count = static_cast<int>(st.column_int(9));
  r.channel_count = static_cast<int>(st.column_int(10));
  r.hash = st.column_text(11);
  r.origin = parse_origin(st.column_text(12)).value_or(Origin::captured);
  r.source_path = st.column_optional_text(13);
  r.created_at = st.column_text(14);
  r.job_id = st.column_optional_int(15);
  return r;
}

Status quick_check(const sql::Database& db) {
  SF_TRY(check_whole_pages(db));
  SF_ASSIGN(sql::Statement st, db.prepare("PRAGMA quick_check"));
  std::string problems;
  for (int n = 0; n < 5; ++n) {
    SF_ASSIGN(const bool row, st.step());
    if (!row) break;
    const std::string line = st.column_text(0);
    if (line == "ok") return {};
    problems += (problems.empty() ? "" : "; ") + line;
  }
  return make_error(ErrorCode::database, "integrity check failed: " + problems, db.path());
}

Error clip_error(const sql::Database& db, std::int64_t id, const std::string& why) {
  return make_error(ErrorCode::database, "clip " + std::to_string(id) + ": " + why, db.path());
}

}  // namespace

std::string_view origin_name(Origin o) { return o == Origin::captured ? "captured" : "generated"; }

std::optional<Origin> parse_origin(std::string_view s) {
  if (s == "captured") return Origin::captured;
  if (s == "generated") return Origin::generated;
  return std::nullopt;
}

std::string InsertOutcome::describe() const {
  if (replaced != 0 && !duplicate) return "clip " + std::to_string(clip_id) + " (replacing clip " + std::to_string(replaced) + ")";
  return duplicate ? "duplicate of clip " + std::to_string(clip_id) + " (same content hash)"
                   : "clip " + std::to_string(clip_id);
}

namespace {

// "file:" URI of `path` that opens it immutable (no -shm, no -wal, no locks).
std::string immutable_uri(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string abs = fs::absolute(path, ec).string();
  static const char* hex = "0123456789ABCDEF";
  std::string uri = "file:";
  for (const unsigned char c : ec ? path : abs) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~') {
      uri += static_cast<char>(c);
    } else {
      uri += '%';
      uri += hex[c >> 4];
      uri += hex[c & 15];
    }
  }
  return uri + "?immutable=1";
}

bool has_wal_content(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path + "-wal", ec);
  return !ec && size > 0;
}

}  // namespace

Status check_whole_pages(const sql::Database& db) {
  // A file that is not a whole number of pages was cut short or written to outside
  // SQLite: SQLite reads the missing end of the last page as zeros, which quick_check
  // cannot tell from a page's unused space (with 64 KiB pages, much of a small corpus's
  // last page). While the -wal holds frames the file's tail may be an unfinished
  // checkpoint (a killed process, or another one checkpointing now), which SQLite
  // completes from the WAL: no verdict then.
  std::error_code ec;
  const auto wal = std::filesystem::file_size(db.path() + "-wal", ec);
  if (!ec && wal > 0) return {};
  SF_ASSIGN(sql::Statement ps, db.prepare("PRAGMA page_size"));
  SF_TRY(ps.step_row());
  const std::int64_t page = ps.column_int(0);
  const auto size = std::filesystem::file_size(db.path(), ec);
  if (!ec && page > 0 && size % static_cast<std::uintmax_t>(page) != 0)
    return make_error(ErrorCode::database,
                      "integrity check failed: the file is " + std::to_string(size) + " bytes, not a whole number of its " +
                          std::to_string(page) + "-byte pages (it was cut short or written to outside SQLite)",
                      db.path());
  return {};
}

Result<Corpus> Corpus::open(const std::string& path, OpenMode mode) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::is_directory(status)) return make_error(ErrorCode::io, "is a folder, not a corpus file", path);
  if (!fs::exists(status) && mode != OpenMode::create)
    return make_error(ErrorCode::not_found, "corpus file does not exist", path);
  // Serialized mode whatever SQLite was built with: enhance's writer thread and the
  // loop that reads the next round's clips share the connection.
  const int flags = SQLITE_OPEN_FULLMUTEX | (mode == OpenMode::read_only    ? SQLITE_OPEN_READONLY
                                             : mode == OpenMode::read_write ? SQLITE_OPEN_READWRITE
                                                                            : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  SF_ASSIGN(sql::Database db, sql::Database::open(path, flags));
  // SQLite opens a file it may not write read-only without saying so.
  if (mode != OpenMode::read_only && sqlite3_db_readonly(db.handle(), "main") == 1)
    return make_error(ErrorCode::io, "the corpus file is read-only for this user; this command needs to write it",
                      path);
  sqlite3_busy_timeout(db.handle(), kBusyTimeoutMs);
  auto inspected = inspect_schema(db);
  const std::string folder = fs::path(path).has_parent_path() ? fs::path(path).parent_path().string() : ".";
  if (!inspected.ok() && ::access(folder.c_str(), W_OK) != 0) {
    // A WAL corpus needs DB-shm (and DB-wal) beside it, which a read-only folder forbids:
    // SQLite says "attempt to write a readonly database" or "unable to open database file".
    if (mode != OpenMode::read_only)
      return make_error(ErrorCode::io,
                        "the folder " + folder + " is not writable, and writing a corpus needs its -wal and -shm "
                        "files beside it",
                        path);
    if (has_wal_content(path))
      return make_error(ErrorCode::io,
                        "the folder " + folder + " is not writable and the corpus has committed changes still in " +
                            path + "-wal, which cannot be read without a -shm file; open it once where its folder "
                            "is writable",
                        path);
    // Nothing waits in a -wal: the file alone is the whole corpus. Read it immutable.
    SF_ASSIGN(db, sql::Database::open(path, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, immutable_uri(path)));
    inspected = inspect_schema(db);
  }
  if (!inspected.ok()) return inspected.take_error();
  const SchemaState state = *inspected;
  if (state.empty && mode != OpenMode::create)
    return make_error(ErrorCode::database, "not a stylefill corpus: the database is empty", path);
  if (mode == OpenMode::read_only) {
    if (state.version < kOldestReadableVersion)
      return make_error(ErrorCode::database,
                        "schema version " + std::to_string(state.version) +
                            " is older than this build's; open it for writing once to upgrade it",
                        path);
  } else {
    // A damaged file is refused before anything, a migration included, writes to it.
    if (!state.empty) SF_TRY(quick_check(db));
    // A new corpus gets 64 KiB pages (SQLite's default is 4 KiB): a clip's frames are
    // 0.1-1 MB, so each was an overflow chain of 25-250 pages, every one written twice
    // (WAL, then checkpoint) with its own system call. Bandai-1's fill spends half the
    // write time it did (docs/PERFORMANCE.md). Set before WAL mode and the first table;
    // an existing file keeps its page size.
    if (state.empty) SF_TRY(db.exec("PRAGMA page_size = 65536"));
    SF_TRY(db.exec("PRAGMA journal_mode = WAL"));
    if (state.version < kSchemaVersion) SF_TRY(migrate(db));
  }
  SF_TRY(db.exec("PRAGMA foreign_keys = ON"));
  Corpus c(std::move(db), mode);
  c.schema_version_ = mode == OpenMode::read_only ? state.version : kSchemaVersion;
  return c;
}

Status Corpus::require_writable() const {
  if (mode_ == OpenMode::read_only)
    return make_error(ErrorCode::internal, "the corpus was opened read-only", path());
  return {};
}

Result<InsertOutcome> Corpus::insert_clip(const NewClip& clip) {
  SF_ASSIGN(auto outcomes, insert_clips(std::span<const NewClip>(&clip, 1)));
  return outcomes.front();
}

Result<std::vector<InsertOutcome>> Corpus::insert_clips(std::span<const NewClip> clips) {
  SF_TRY(require_writable());
  SF_ASSIGN(sql::Transaction tx, sql::Transaction::begin(db_));
  std::vector<InsertOutcome> out;
  out.reserve(clips.size());
  for (const NewClip& c : clips) {
    SF_ASSIGN(InsertOutcome o, insert_in_transaction(c));
    out.push_back(std::move(o));
  }
  SF_TRY(tx.commit());
  return out;
}

Result<InsertOutcome> Corpus::insert_clip_in(const sql::Transaction&, const NewClip& clip) {
  SF_TRY(require_writable());
  return insert_in_transaction(clip);
}

Result<InsertOutcome> Corpus::insert_in_transaction(const NewClip& clip) {
  const std::string source = clip.source_path.empty() ? clip.labels.name : clip.source_path;
  if (!clip.animation || !clip.animation->skeleton)
    return make_error(ErrorCode::internal, "insert without an animation", source);
  if (clip.provenance && clip.provenance_text)
    return make_error(ErrorCode::internal, "a clip with its provenance both as a document and as text", source);
  const motion::Animation& a = *clip.animation;
  const int channels = a.skeleton->channel_count();
  if (a.frame_count < 1 || !(a.frame_time > 0) || !std::isfinite(a.frame_time) ||
      a.values.size() != static_cast<std::size_t>(a.frame_count) * channels)
    return make_error(ErrorCode::validation, "animation has no frames, a bad frame time or the wrong value count",
                      source);
  for (double v : a.values)
    if (!std::isfinite(v)) return make_error(ErrorCode::validation, "animation holds a non-finite value", source);

  const std::string sk_text = skeleton_text(*a.skeleton);
  const std::string sk_hash = sha256_hex(sk_text);
  std::vector<unsigned char> own_blob;
  if (!clip.frames_blob) own_blob = encode_frames(a);
  const std::vector<unsigned char>& blob = clip.frames_blob ? *clip.frames_blob : own_blob;
  if (blob.size() != static_cast<std::size_t>(8) * a.frame_count * channels)
    return make_error(ErrorCode::internal, "frames blob does not match the animation", source);
  InsertOutcome outcome;
  outcome.hash = clip.content_hash ? *clip.content_hash
                                   : content_hash(sk_hash, a.frame_time, a.frame_count, channels, blob);

  SF_ASSIGN(sql::Statement dup, db_.prepare("SELECT id FROM clips WHERE hash = ?1"));
  SF_TRY(dup.bind_all(outcome.hash));
  SF_ASSIGN(const bool present, dup.step());
  if (present) {
    outcome.clip_id = dup.column_int(0);
    outcome.duplicate = true;
    return outcome;
  }
  const ClipLabels& l = clip.labels;
  if (clip.replace && clip.origin == Origin::captured) {
    SF_ASSIGN(sql::Statement same, db_.prepare("SELECT id FROM clips WHERE action = ?1 AND style = ?2 AND take = ?3 "
                                               "AND origin = 'captured'"));
    SF_TRY(same.bind_all(l.action, l.style, l.take));
    SF_ASSIGN(const bool found, same.step());
    if (found) {
      outcome.replaced = same.column_int(0);
      SF_ASSIGN(sql::Statement del, db_.prepare("DELETE FROM clips WHERE id = ?1"));
      SF_TRY(del.bind_all(outcome.replaced));
      SF_TRY(del.run());
    }
  }
  SF_ASSIGN(sql::Statement taken, db_.prepare("SELECT id, take = ?3 FROM clips WHERE action = ?1 AND style = ?2 "
                                              "AND (take = ?3 OR name = ?4) ORDER BY id LIMIT 1"));
  SF_TRY(taken.bind_all(l.action, l.style, l.take, l.name));
  SF_ASSIGN(const bool clash, taken.step());
  if (clash) {
    const std::string what = taken.column_int(1) ? "take '" + l.take + "'" : "clip name '" + l.name + "'";
    return make_error(ErrorCode::conflict,
                      "action '" + l.action + "', style '" + l.style + "', " + what + " already belong to clip " +
                          std::to_string(taken.column_int(0)) + ", which has other content",
                      source);
  }
  SF_ASSIGN(const std::int64_t skeleton_id, store_skeleton(*a.skeleton, sk_text, sk_hash));
  SF_ASSIGN(sql::Statement ins,
            db_.prepare("INSERT INTO clips (name, action, style, take, skeleton_id, frame_time, fps, frame_count, "
                        "channel_count, frames, hash, origin, source_path, job_id, created_at) VALUES (?1, ?2, ?3, "
                        "?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))"));
  const std::optional<std::string> src =
      clip.source_path.empty() ? std::nullopt : std::optional<std::string>(clip.source_path);
  SF_TRY(ins.bind_all(l.name, l.action, l.style, l.take, skeleton_id, a.frame_time, a.fps(), a.frame_count,
                      channels, std::span<const unsigned char>(blob), outcome.hash, origin_name(clip.origin), src,
                      clip.job_id));
  Status st = ins.run();
  if (!st.ok()) {
    Error e = st.take_error();
    e.message = "cannot store the clip: " + e.message;
    e.file = source;
    return e;
  }
  outcome.clip_id = db_.last_insert_rowid();
  if (clip.provenance || clip.provenance_text) {
    SF_ASSIGN(sql::Statement prov, db_.prepare("INSERT INTO provenance (clip_id, document) VALUES (?1, ?2)"));
    SF_TRY(prov.bind_all(outcome.clip_id, clip.provenance_text ? *clip.provenance_text
                                                               : clip.provenance->dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
    SF_TRY(prov.run());
  }
  return outcome;
}

Result<std::int64_t> Corpus::store_skeleton(const motion::Skeleton& skeleton, const std::string& text,
                                            const std::string& hash) {
  SF_ASSIGN(sql::Statement ins, db_.prepare("INSERT INTO skeletons (hash, joint_count, channel_count, hierarchy) "
                                            "VALUES (?1, ?2, ?3, ?4) ON CONFLICT (hash) DO NOTHING"));
  SF_TRY(ins.bind_all(hash, skeleton.joint_count(), skeleton.channel_count(), text));
  SF_TRY(ins.run());
  SF_ASSIGN(sql::Statement sel, db_.prepare("SELECT id FROM skeletons WHERE hash = ?1"));
  SF_TRY(sel.bind_all(hash));
  SF_TRY(sel.step_row());
  return sel.column_int(0);
}

Result<std::vector<ClipRecord>> Corpus::list_clips(const ClipFilter& filter) const {
  SF_ASSIGN(sql::Statement st, db_.prepare(std::string(kRecordSelect) +
                                           "WHERE (?1 IS NULL OR c.action = ?1) AND (?2 IS NULL OR c.style = ?2) "
                                           "AND (?3 IS NULL OR c.origin = ?3) ORDER BY c.id"));
  std::optional<std::string_view> origin;
  if (filter.origin) origin = origin_name(*filter.origin);
  SF_TRY(st.bind_all(filter.action, filter.style, origin));
  std::vector<ClipRecord> out;
  for (;;) {
    SF_ASSIGN(const bool row, st.step());
    if (!row) return out;
    out.push_back(read_record(st));
  }
}

bool canonical_less(const ClipRecord& a, const ClipRecord& b) {
  return std::tie(a.name, a.action, a.style, a.take) < std::tie(b.name, b.action, b.style, b.take);
}

void sort_canonical(std::vector<ClipRecord>& clips) { std::sort(clips.begin(), clips.end(), canonical_less); }

Result<ClipRecord> Corpus::clip(std::int64_t id) const {
  SF_ASSIGN(sql::Statement st, db_.prepare(std::string(kRecordSelect) + "WHERE c.id = ?1"));
  SF_TRY(st.bind_all(id));
  SF_ASSIGN(const bool row, st.step());
  if (!row) return make_error(ErrorCode::not_found, "no clip with id " + std::to_string(id), path());
  return read_record(st);
}

Result<std::int64_t> Corpus::clip_count() const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT count(*) FROM clips"));
  SF_TRY(st.step_row());
  return st.column_int(0);
}

Result<std::optional<nlohmann::json>> Corpus::provenance(std::int64_t clip_id) const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT document FROM provenance WHERE clip_id = ?1"));
  SF_TRY(st.bind_all(clip_id));
  SF_ASSIGN(const bool row, st.step());
  if (!row) return std::optional<nlohmann::json>();
  auto doc = nlohmann::json::parse(st.column_text(0), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return clip_error(db_, clip_id, "provenance is not valid JSON");
  return std::optional<nlohmann::json>(std::move(doc));
}

Result<std::map<std::int64_t, std::string>> Corpus::provenance_member(std::string_view path) const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT clip_id, json_extract(document, ?1) FROM provenance ORDER BY clip_id"));
  SF_TRY(st.bind_all(std::string(path)));
  std::map<std::int64_t, std::string> out;
  for (;;) {
    SF_ASSIGN(const bool row, st.step());
    if (!row) break;
    out[st.column_int(0)] = st.column_text(1);
  }
  return out;
}

Result<SkeletonRecord> Corpus::skeleton(std::int64_t skeleton_id) const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT hash, joint_count, channel_count FROM skeletons WHERE id = ?1"));
  SF_TRY(st.bind_all(skeleton_id));
  SF_ASSIGN(const bool row, st.step());
  if (!row) return make_error(ErrorCode::not_found, "no skeleton with id " + std::to_string(skeleton_id), path());
  return SkeletonRecord{skeleton_id, st.column_text(0), static_cast<int>(st.column_int(1)),
                        static_cast<int>(st.column_int(2))};
}

Result<motion::SkeletonPtr> Corpus::load_skeleton(std::int64_t skeleton_id) const {
  if (const auto it = skeletons_.find(skeleton_id); it != skeletons_.end()) return it->second;
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT hash, hierarchy, channel_count FROM skeletons WHERE id = ?1"));
  SF_TRY(st.bind_all(skeleton_id));
  SF_TRY(st.step_row());
  const std::string hash = st.column_text(0);
  const std::string name = path() + " skeleton " + std::to_string(skeleton_id);
  // The reader parses whole files only: give the hierarchy one frame of zeros.
  std::string text = st.column_text(1) + "MOTION\nFrames: 1\nFrame Time: 1\n";
  for (std::int64_t c = 0; c < st.column_int(2); ++c) text += "0 ";
  text += '\n';
  SF_ASSIGN(const bvh::BvhDocument doc, bvh::read_bvh(text, name));
  SF_ASSIGN(const motion::Animation probe, motion::build_animation(doc));
  if (skeleton_hash(*probe.skeleton) != hash)
    return make_error(ErrorCode::database, "stored hierarchy does not match its hash", name);
  skeletons_.emplace(skeleton_id, probe.skeleton);
  return probe.skeleton;
}

Result<StoredFrames> Corpus::read_frames(std::int64_t clip_id) const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT c.skeleton_id, c.frame_time, c.frame_count, c.channel_count, "
                                           "c.frames, c.hash, s.hash FROM clips c JOIN skeletons s "
                                           "ON s.id = c.skeleton_id WHERE c.id = ?1"));
  SF_TRY(st.bind_all(clip_id));
  SF_ASSIGN(const bool row, st.step());
  if (!row) return make_error(ErrorCode::not_found, "no clip with id " + std::to_string(clip_id), path());
  StoredFrames out;
  out.clip_id = clip_id;
  SF_ASSIGN(out.skeleton, load_skeleton(st.column_int(0)));
  out.frame_time = st.column_double(1);
  out.frame_count = static_cast<int>(st.column_int(2));
  out.channel_count = static_cast<int>(st.column_int(3));
  if (out.channel_count != out.skeleton->channel_count())
    return clip_error(db_, clip_id, "channel count does not match its skeleton");
  const auto blob = st.column_blob(4);
  out.blob.assign(blob.begin(), blob.end());
  out.hash = st.column_text(5);
  out.skeleton_hash = st.column_text(6);
  out.database = path();
  return out;
}

Status StoredFrames::check() const {
  if (content_hash(skeleton_hash, frame_time, frame_count, channel_count, blob) != hash)
    return make_error(ErrorCode::database,
                      "clip " + std::to_string(clip_id) + ": stored frames do not match the content hash (the file is damaged)",
                      database);
  return {};
}

Result<motion::Animation> StoredFrames::decode() const {
  SF_TRY(check());
  motion::Animation anim;
  anim.skeleton = skeleton;
  anim.frame_time = frame_time;
  anim.frame_count = frame_count;
  SF_TRY(decode_frames(blob, frame_count, channel_count, anim.values, database + " clip " + std::to_string(clip_id)));
  return anim;
}

Result<motion::Animation> Corpus::load_animation(std::int64_t clip_id) const {
  SF_ASSIGN(const StoredFrames stored, read_frames(clip_id));
  return stored.decode();
}

Result<std::optional<std::string>> Corpus::meta(std::string_view key) const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT value FROM meta WHERE key = ?1"));
  SF_TRY(st.bind_all(key));
  SF_ASSIGN(const bool row, st.step());
  if (!row) return std::optional<std::string>();
  return std::optional<std::string>(st.column_text(0));
}

Result<std::optional<std::string>> Corpus::neutral_style() const { return meta("neutral_style"); }

Status Corpus::set_neutral_style(std::string_view name, bool force) {
  SF_TRY(require_writable());
  SF_ASSIGN(const std::string style, normalize_label(name, "neutral style", path()));
  SF_ASSIGN(sql::Transaction tx, sql::Transaction::begin(db_));
  SF_ASSIGN(const std::optional<std::string> current, neutral_style());
  if (current == style) return {};
  if (current && !force)
    return make_error(ErrorCode::conflict,
                      "the corpus's neutral style is '" + *current + "'; changing it to '" + style +
                          "' needs force",
                      path());
  SF_ASSIGN(sql::Statement st, db_.prepare("INSERT INTO meta (key, value) VALUES ('neutral_style', ?1) "
                                           "ON CONFLICT (key) DO UPDATE SET value = excluded.value"));
  SF_TRY(st.bind_all(style));
  SF_TRY(st.run());
  return tx.commit();
}

}  // namespace stylefill::corpus
