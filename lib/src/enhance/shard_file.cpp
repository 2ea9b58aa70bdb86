#include "stylefill/enhance/shard_file.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <charconv>
#include <map>
#include <optional>

#include "stylefill/generated/schemas.hpp"

namespace stylefill::enhance {

namespace fs = std::filesystem;
namespace sql = corpus::sql;

namespace {

Error io_error(const std::string& what, const std::string& path) {
  return make_error(ErrorCode::io, what + ": " + std::strerror(errno), path);
}

Status fsync_path(const std::string& path, bool folder) {
  const int fd = ::open(path.c_str(), (folder ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) return io_error("cannot open for fsync", path);
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return io_error("fsync failed", path);
  return {};
}

// True when `path` is a SQLite file whose header says it is a shard.
bool is_shard_file(const std::string& path) {
  auto db = sql::Database::open(path, SQLITE_OPEN_READONLY);
  if (!db.ok()) return false;
  auto st = db->prepare("SELECT value FROM header WHERE key = 'format'");
  if (!st.ok()) return false;
  auto row = st->step();
  return row.ok() && *row && st->column_text(0) == kShardFormat;
}

// The CREATE statements of the tables of `db`, by name, as SQLite keeps them.
Result<std::map<std::string, std::string>> table_sql(const sql::Database& db) {
  SF_ASSIGN(sql::Statement st, db.prepare("SELECT name, sql FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE "
                                          "'sqlite\\_%' ESCAPE '\\' ORDER BY name"));
  std::map<std::string, std::string> out;
  while (true) {
    SF_ASSIGN(const bool row, st.step());
    if (!row) break;
    out[st.column_text(0)] = st.column_text(1);
  }
  return out;
}

// The tables schemas/shard.sql makes, from a database of its own: a shard whose tables
// differ (a column without STRICT's types, a constraint dropped) is not read.
const std::map<std::string, std::string>& shard_tables() {
  static const std::map<std::string, std::string> tables = [] {
    auto db = sql::Database::open(":memory:", SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_MEMORY);
    if (!db.ok() || !db->exec(schemas::shard_sql).ok()) return std::map<std::string, std::string>{};
    auto t = table_sql(*db);
    return t.ok() ? *t : std::map<std::string, std::string>{};
  }();
  return tables;
}

// A header value that is a whole number written as std::to_string writes it, within int.
std::optional<int> whole(const std::string& text) {
  int v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || std::to_string(v) != text) return std::nullopt;
  return v;
}

}  // namespace

Result<std::unique_ptr<ShardWriter>> ShardWriter::create(const std::string& path, const ShardHeader& h,
                                                         const std::vector<ShardItem>& items) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return make_error(ErrorCode::io, "is a folder, not a shard file", path);
  if (fs::exists(fs::symlink_status(path, ec)) && !is_shard_file(path))
    return make_error(ErrorCode::conflict, "exists and is not a stylefill shard file; refusing to replace it", path);
  // Host and pid: runs of this shard on two nodes never share a temporary file.
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "host");
  const std::string tmp = path + ".stylefill-tmp-" + host + "-" + std::to_string(::getpid());
  fs::remove(tmp, ec);  // left by an earlier process of this host and pid
  SF_ASSIGN(sql::Database db, sql::Database::open(tmp, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                                                           SQLITE_OPEN_FULLMUTEX));
  std::unique_ptr<ShardWriter> w(new ShardWriter(path, tmp, std::move(db)));
  sql::Database& d = *w->db_;
  // Nobody sees the file before it is complete and renamed: no journal, one fsync at the end.
  SF_TRY(d.exec("PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF"));
  SF_TRY(d.exec("BEGIN"));
  SF_TRY(d.exec(schemas::shard_sql));
  SF_ASSIGN(sql::Statement put, d.prepare("INSERT INTO header (key, value) VALUES (?1, ?2)"));
  nlohmann::json replaced = nlohmann::json::array();
  for (const auto& [a, s] : h.replaced_cells) replaced.push_back({a, s});
  const std::pair<const char*, std::string> rows[] = {
      {"format", std::string(kShardFormat)}, {"shard_version", std::to_string(kShardVersion)},
      {"tool_version", h.tool_version},      {"git_commit", h.git_commit},
      {"settings_hash", h.settings_hash},    {"corpus_state", h.corpus_state},
      {"plan_digest", h.plan_digest},        {"shard_index", std::to_string(h.index)},
      {"shard_count", std::to_string(h.count)}, {"job_config", h.job_config.dump()},
      {"replaced_cells", replaced.dump()},   {"removed_clips", nlohmann::json(h.removed_clips).dump()}};
  for (const auto& [k, v] : rows) {
    put.reset();
    SF_TRY(put.bind_all(k, v));
    SF_TRY(put.run());
  }
  SF_ASSIGN(sql::Statement item, d.prepare("INSERT INTO items (seq, shard, action, style, input_id, input_hash) "
                                           "VALUES (?1, ?2, ?3, ?4, ?5, ?6)"));
  for (const ShardItem& it : items) {
    item.reset();
    SF_TRY(item.bind_all(it.seq, it.shard, it.action, it.style, it.input_id, it.input_hash));
    SF_TRY(item.run());
  }
  return w;
}

ShardWriter::~ShardWriter() {
  if (committed_) return;
  db_.reset();
  std::error_code ec;
  fs::remove(tmp_, ec);
}

Status ShardWriter::add(const ShardClip& c) {
  SF_ASSIGN(sql::Statement st, db_->prepare("INSERT INTO clips (seq, name, action, style, take, frame_time, "
                                            "frame_count, channel_count, frames, hash, provenance) "
                                            "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)"));
  SF_TRY(st.bind_all(c.seq, c.name, c.action, c.style, c.take, c.frame_time, c.frame_count, c.channel_count,
                     c.frames, c.hash, c.provenance));
  return st.run();
}

Status ShardWriter::commit() {
  SF_TRY(db_->exec("COMMIT"));
  db_.reset();  // closes the file
  SF_TRY(fsync_path(tmp_, false));
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) return io_error("cannot rename " + tmp_ + " into place", path_);
  committed_ = true;
  const fs::path parent = fs::path(path_).has_parent_path() ? fs::path(path_).parent_path() : fs::path(".");
  SF_TRY(fsync_path(parent.string(), true));
  // Temporary files of earlier runs of this shard that were killed (on any node): the
  // shard is complete now, so they are garbage. (A run of the same shard still going
  // elsewhere then fails loudly at its rename.)
  const std::string prefix = fs::path(path_).filename().string() + ".stylefill-tmp-";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(parent, ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) fs::remove(e.path(), ec);
  return {};
}

Result<ShardReader> ShardReader::open(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return make_error(ErrorCode::not_found, "no shard file here", path);
  SF_ASSIGN(sql::Database db, sql::Database::open(path, SQLITE_OPEN_READONLY));
  ShardReader r(std::move(db));
  auto bad = [&](const std::string& why) { return make_error(ErrorCode::validation, "not a usable shard: " + why, path); };
  std::map<std::string, std::string> kv;
  {
    auto st = r.db_.prepare("SELECT key, value FROM header");
    if (!st.ok()) return bad("no header table (" + st.error().message + ")");
    while (true) {
      SF_ASSIGN(const bool row, st->step());
      if (!row) break;
      kv[st->column_text(0)] = st->column_text(1);
    }
  }
  if (kv["format"] != kShardFormat) return bad("header format is not '" + std::string(kShardFormat) + "'");
  if (kv["shard_version"] != std::to_string(kShardVersion))
    return bad("shard version '" + kv["shard_version"] + "' is not " + std::to_string(kShardVersion));
  {
    auto tables = table_sql(r.db_);
    if (!tables.ok()) return bad("its schema cannot be read (" + tables.error().message + ")");
    if (shard_tables().empty()) return make_error(ErrorCode::internal, "the shard schema does not build", path);
    if (*tables != shard_tables()) return bad("its tables are not those of schemas/shard.sql");
  }
  for (const char* key : {"tool_version", "git_commit", "settings_hash", "corpus_state", "plan_digest", "shard_index",
                          "shard_count", "job_config", "replaced_cells", "removed_clips"})
    if (!kv.count(key)) return bad(std::string("header has no '") + key + "'");
  ShardHeader& h = r.header_;
  h.tool_version = kv["tool_version"];
  h.git_commit = kv["git_commit"];
  h.settings_hash = kv["settings_hash"];
  h.corpus_state = kv["corpus_state"];
  h.plan_digest = kv["plan_digest"];
  const std::optional<int> index = whole(kv["shard_index"]), count = whole(kv["shard_count"]);
  if (!index || !count) return bad("shard_index or shard_count is not a whole number");
  h.index = *index;
  h.count = *count;
  if (h.count < 1 || h.index < 1 || h.index > h.count)
    return bad("shard " + std::to_string(h.index) + "/" + std::to_string(h.count) + " is out of range");
  h.job_config = nlohmann::json::parse(kv["job_config"], nullptr, false);
  const nlohmann::json replaced = nlohmann::json::parse(kv["replaced_cells"], nullptr, false);
  if (h.job_config.is_discarded() || !replaced.is_array()) return bad("job_config or replaced_cells is not JSON");
  for (const auto& c : replaced) {
    if (!c.is_array() || c.size() != 2 || !c[0].is_string() || !c[1].is_string())
      return bad("replaced_cells holds something other than [action, style]");
    h.replaced_cells.emplace_back(c[0].get<std::string>(), c[1].get<std::string>());
  }
  const nlohmann::json removed = nlohmann::json::parse(kv["removed_clips"], nullptr, false);
  if (!removed.is_array()) return bad("removed_clips is not a JSON array");
  for (const auto& id : removed) {
    if (!id.is_number_integer() || id.get<std::int64_t>() < 1) return bad("removed_clips holds something other than clip ids");
    h.removed_clips.push_back(id.get<std::int64_t>());
  }
  SF_ASSIGN(sql::Statement items,
            r.db_.prepare("SELECT seq, shard, action, style, input_id, input_hash FROM items ORDER BY seq"));
  while (true) {
    SF_ASSIGN(const bool row, items.step());
    if (!row) break;
    ShardItem it;
    const std::int64_t seq = items.column_int(0), shard = items.column_int(1);
    if (seq != static_cast<std::int64_t>(r.items_.size()))
      return bad("its items are not numbered 0, 1, ... (item " + std::to_string(seq) + " at " +
                 std::to_string(r.items_.size()) + ")");
    if (shard < 1 || shard > h.count)
      return bad("item " + std::to_string(seq) + " belongs to shard " + std::to_string(shard) + " of " + std::to_string(h.count));
    it.seq = static_cast<int>(seq);
    it.shard = static_cast<int>(shard);
    it.action = items.column_text(2);
    it.style = items.column_text(3);
    it.input_id = items.column_int(4);
    it.input_hash = items.column_text(5);
    r.items_.push_back(std::move(it));
  }
  if (plan_digest(r.items_, h.replaced_cells, h.removed_clips) != h.plan_digest)
    return bad("its items do not match its plan digest (the file was changed after it was written)");
  return r;
}

Result<std::vector<int>> ShardReader::clip_seqs() const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT seq FROM clips ORDER BY seq"));
  std::vector<int> out;
  while (true) {
    SF_ASSIGN(const bool row, st.step());
    if (!row) break;
    out.push_back(static_cast<int>(st.column_int(0)));
  }
  return out;
}

Result<ShardClip> ShardReader::clip(int seq) const {
  SF_ASSIGN(sql::Statement st, db_.prepare("SELECT name, action, style, take, frame_time, frame_count, channel_count, "
                                           "frames, hash, provenance FROM clips WHERE seq = ?1"));
  SF_TRY(st.bind_all(seq));
  SF_ASSIGN(const bool row, st.step());
  if (!row) return make_error(ErrorCode::not_found, "no clip for item " + std::to_string(seq), path());
  ShardClip c;
  c.seq = seq;
  c.name = st.column_text(0);
  c.action = st.column_text(1);
  c.style = st.column_text(2);
  c.take = st.column_text(3);
  c.frame_time = st.column_double(4);
  c.frame_count = static_cast<int>(st.column_int(5));
  c.channel_count = static_cast<int>(st.column_int(6));
  const auto blob = st.column_blob(7);
  c.frames.assign(blob.begin(), blob.end());
  c.hash = st.column_text(8);
  c.provenance = st.column_text(9);
  return c;
}

}  // namespace stylefill::enhance
