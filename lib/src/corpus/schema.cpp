#include "stylefill/corpus/schema.hpp"

#include <sqlite3.h>

#include "stylefill/generated/schemas.hpp"
#include "stylefill/generated/version.hpp"

namespace stylefill::corpus {

namespace {

Status create_v1(sql::Database& db) {
  SF_TRY(db.exec(schemas::corpus_sql));
  SF_ASSIGN(sql::Statement st, db.prepare("INSERT INTO meta (key, value) VALUES ('created_by', ?1), "
                                          "('created_at', strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))"));
  SF_TRY(st.bind_all(std::string(kToolName) + " " + kVersion + " (" + kGitCommit + ")"));
  return st.run();
}

Status add_analysis_cache(sql::Database& db) { return db.exec(schemas::corpus_v2_sql); }

Status add_record_index(sql::Database& db) { return db.exec(schemas::corpus_v3_sql); }

constexpr Migration kMigrations[] = {
    {0, "create the version 1 schema (meta, skeletons, jobs, clips, provenance)", create_v1},
    {1, "add the analysis cache (analysis_cache, analysis_reference)", add_analysis_cache},
    {2, "add the clips' record index (clips_record: listing clips reads no frames)", add_record_index},
};
static_assert(std::size(kMigrations) == kSchemaVersion, "one migration step per schema version");

Result<std::int64_t> query_int(const sql::Database& db, std::string_view sql) {
  SF_ASSIGN(sql::Statement st, db.prepare(sql));
  SF_TRY(st.step_row());
  return st.column_int(0);
}

}  // namespace

std::span<const Migration> migrations() { return kMigrations; }

Result<SchemaState> inspect_schema(const sql::Database& db) {
  auto foreign = [&](const std::string& why) {
    return make_error(ErrorCode::database, "not a stylefill corpus: " + why, db.path());
  };
  // The first read of the file is where SQLite notices garbage ("file is not a
  // database") or corruption ("database disk image is malformed").
  auto version = query_int(db, "PRAGMA user_version");
  if (!version.ok()) {
    std::string why = version.error().message;
    if (const auto colon = why.find(": "); colon != std::string::npos) why = why.substr(colon + 2);
    switch (sqlite3_extended_errcode(db.handle()) & 0xff) {
      case SQLITE_NOTADB: return foreign(why);  // "file is not a database"
      case SQLITE_CORRUPT: return make_error(ErrorCode::database, "the corpus file is damaged: " + why, db.path());
      default: return make_error(ErrorCode::database, "cannot read the corpus: " + why, db.path());
    }
  }
  SchemaState s;
  s.version = static_cast<int>(*version);
  SF_ASSIGN(const std::int64_t objects, query_int(db, "SELECT count(*) FROM sqlite_schema"));
  s.empty = objects == 0;
  SF_ASSIGN(const std::int64_t has_meta,
            query_int(db, "SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = 'meta'"));
  if (has_meta) {
    SF_ASSIGN(sql::Statement st, db.prepare("SELECT value FROM meta WHERE key = 'format'"));
    SF_ASSIGN(const bool row, st.step());
    s.ours = row && st.column_text(0) == kCorpusFormat;
  }
  if (s.version < 0) return foreign("negative schema version " + std::to_string(s.version));
  if (!s.ours && !s.empty)
    return foreign("a SQLite database of another program (it has tables but no stylefill meta.format)");
  if (!s.ours && s.version != 0)
    return foreign("an empty SQLite database with user_version " + std::to_string(s.version));
  if (s.ours && s.version == 0) return foreign("stylefill tables without a schema version");
  if (s.version > kSchemaVersion)
    return make_error(ErrorCode::database,
                      "written by a newer stylefill: schema version " + std::to_string(s.version) +
                          ", this build knows up to " + std::to_string(kSchemaVersion),
                      db.path());
  return s;
}

Status migrate(sql::Database& db) {
  SF_ASSIGN(sql::Transaction tx, sql::Transaction::begin(db));
  SF_ASSIGN(const SchemaState s, inspect_schema(db));
  for (int v = s.version; v < kSchemaVersion; ++v) {
    const Migration& m = kMigrations[v];
    Status st = m.apply(db);
    if (!st.ok()) {
      Error e = st.take_error();
      e.message = "migration from schema version " + std::to_string(v) + " (" + std::string(m.description) +
                  ") failed: " + e.message;
      return e;
    }
    SF_TRY(db.exec("PRAGMA user_version = " + std::to_string(v + 1)));
  }
  return tx.commit();
}

}  // namespace stylefill::corpus
