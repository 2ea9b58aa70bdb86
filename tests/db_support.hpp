#pragma once
// Looking at a corpus file behind the library's back, with the plain SQLite API: the
// checks every crash, concurrency and damage test ends with.

#include <doctest/doctest.h>
#include <sqlite3.h>

#include <algorithm>
#include <string>
#include <vector>

#include "support.hpp"

namespace stylefill::test {

// Every row's first column as text, from a read-only connection.
inline std::vector<std::string> sql_column(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  const int rc = sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_close(h);
    FAIL("cannot open " << db.string() << ": " << sqlite3_errstr(rc));
  }
  sqlite3_busy_timeout(h, 5000);
  sqlite3_stmt* st = nullptr;
  std::vector<std::string> out;
  const int prep = sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr);
  std::string error = prep == SQLITE_OK ? "" : sqlite3_errmsg(h);
  for (int step = prep == SQLITE_OK ? sqlite3_step(st) : SQLITE_DONE; step == SQLITE_ROW; step = sqlite3_step(st)) {
    const unsigned char* t = sqlite3_column_text(st, 0);
    out.push_back(t ? reinterpret_cast<const char*>(t) : "NULL");
  }
  sqlite3_finalize(st);
  sqlite3_close(h);
  REQUIRE_MESSAGE(error.empty(), sql << ": " << error);
  return out;
}

// Runs SQL (several statements allowed) on a file with the plain SQLite API, behind the
// corpus's back; fails the test with SQLite's message.
inline void exec_sql(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(h);
  REQUIRE_MESSAGE(rc == SQLITE_OK, sql << ": " << msg);
}

// The first row's first column as a number (a count).
inline long long sql_count(const fs::path& db, const std::string& sql) {
  const auto rows = sql_column(db, sql);
  REQUIRE_MESSAGE(rows.size() == 1, sql);
  return std::stoll(rows.front());
}

// Every clip's content hash, sorted, duplicates kept (so a duplicate shows).
inline std::vector<std::string> all_content_hashes(const fs::path& db) {
  auto h = sql_column(db, "SELECT hash FROM clips");
  std::sort(h.begin(), h.end());
  return h;
}

// The invariants a corpus keeps whatever happened to the process writing it:
// SQLite's integrity check passes, foreign keys hold, every generated clip has
// exactly one provenance document and no provenance lacks its clip, and no clip is
// stored twice (by content, by labels or by export path). With `settled`, no job is
// left marked running either.
inline void check_corpus_consistent(const fs::path& db, bool settled = true) {
  CAPTURE(db.string());
  CHECK(sql_column(db, "PRAGMA integrity_check") == std::vector<std::string>{"ok"});
  CHECK(sql_column(db, "PRAGMA foreign_key_check").empty());
  CHECK(sql_count(db, "SELECT count(*) FROM provenance p LEFT JOIN clips c ON c.id = p.clip_id WHERE c.id IS NULL") == 0);
  CHECK(sql_count(db, "SELECT count(*) FROM clips c LEFT JOIN provenance p ON p.clip_id = c.id "
                      "WHERE c.origin = 'generated' AND p.clip_id IS NULL") == 0);
  CHECK(sql_count(db, "SELECT count(*) FROM clips c JOIN provenance p ON p.clip_id = c.id "
                      "WHERE c.origin = 'captured'") == 0);
  CHECK(sql_count(db, "SELECT count(*) - count(DISTINCT hash) FROM clips") == 0);
  CHECK(sql_count(db, "SELECT count(*) FROM (SELECT 1 FROM clips GROUP BY action, style, take HAVING count(*) > 1)") == 0);
  CHECK(sql_count(db, "SELECT count(*) FROM (SELECT 1 FROM clips GROUP BY action, style, name HAVING count(*) > 1)") == 0);
  CHECK(sql_count(db, "SELECT count(*) FROM clips WHERE job_id IS NOT NULL AND job_id NOT IN (SELECT id FROM jobs)") == 0);
  if (settled) CHECK(sql_count(db, "SELECT count(*) FROM jobs WHERE status = 'running'") == 0);
}

}  // namespace stylefill::test
