#pragma once
// The corpus schema's versions and the migrations between them. The version lives in
// PRAGMA user_version; schemas/corpus.sql is version 1, corpus-v2.sql the step to 2,
// corpus-v3.sql the step to 3. A future version N+1 adds one
// step to migrations() and never changes what an earlier step does.

#include <span>
#include <string_view>

#include "stylefill/corpus/sqlite.hpp"

namespace stylefill::corpus {

// The newest schema version this build knows. Version 2 (schemas/corpus-v2.sql) adds
// the analysis cache only, so a read-only open accepts version 1 too: a reader treats
// the missing cache as empty (Corpus::has_analysis_cache). Version 3 (corpus-v3.sql)
// adds an index only (an older file reads the same, slower).
inline constexpr int kSchemaVersion = 3;
inline constexpr int kOldestReadableVersion = 1;
// meta.format of every stylefill corpus.
inline constexpr std::string_view kCorpusFormat = "stylefill-corpus";

// One step from version `from` to `from + 1`, run inside the migration transaction.
struct Migration {
  int from = 0;
  std::string_view description;
  Status (*apply)(sql::Database& db);
};

// Every step, ordered: migrations()[i].from == i, and the last one reaches kSchemaVersion.
std::span<const Migration> migrations();

// What an open connection holds, before any change.
struct SchemaState {
  int version = 0;      // PRAGMA user_version
  bool empty = true;    // no tables, views or indexes at all
  bool ours = false;    // meta.format == kCorpusFormat
};

// Reads the state; fails with "not a stylefill corpus: ..." on a non-SQLite or corrupt
// file, and refuses a foreign SQLite database or one from a newer stylefill.
Result<SchemaState> inspect_schema(const sql::Database& db);

// Brings an empty or older database to kSchemaVersion in one IMMEDIATE transaction
// (re-reading the version under the write lock, so two processes creating the same
// file at once do not both apply version 1).
Status migrate(sql::Database& db);

}  // namespace stylefill::corpus
