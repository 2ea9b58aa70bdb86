#include "stylefill/corpus/sqlite.hpp"

#include <sqlite3.h>

#include <climits>
#include <cstring>

namespace stylefill::corpus::sql {

namespace {
// What an I/O error was doing, from its extended code.
const char* io_step(int extended) {
  switch (extended) {
    case SQLITE_IOERR_WRITE: return "writing";
    case SQLITE_IOERR_READ:
    case SQLITE_IOERR_SHORT_READ: return "reading";
    case SQLITE_IOERR_FSYNC:
    case SQLITE_IOERR_DIR_FSYNC: return "syncing";
    case SQLITE_IOERR_TRUNCATE: return "truncating";
    case SQLITE_IOERR_SHMOPEN:
    case SQLITE_IOERR_SHMSIZE:
    case SQLITE_IOERR_SHMMAP: return "the -shm file";
    default: return nullptr;
  }
}

// SQLite's message, plus what failed and the operating system's reason where SQLite
// kept it: "disk I/O error (writing: File too large)".
std::string db_message(sqlite3* db, int rc) {
  std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  const int extended = db ? sqlite3_extended_errcode(db) : rc;
  const int primary = extended & 0xff;
  if (primary != SQLITE_IOERR && primary != SQLITE_FULL && primary != SQLITE_CANTOPEN) return msg;
  const char* step = primary == SQLITE_IOERR ? io_step(extended) : nullptr;
  const int sys = db ? sqlite3_system_errno(db) : 0;
  if (step && sys) return msg + " (" + step + ": " + std::strerror(sys) + ")";
  if (step) return msg + " (" + step + ")";
  if (sys) return msg + " (" + std::strerror(sys) + ")";
  return msg;
}

// "<what>: <message>"; damage is named as such whatever statement met it.
Error db_error(sqlite3* db, const std::string& path, std::string_view what) {
  const int primary = sqlite3_extended_errcode(db) & 0xff;
  if (primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB)
    return make_error(ErrorCode::database, "the corpus file is damaged: " + db_message(db, SQLITE_ERROR), path);
  return make_error(ErrorCode::database, std::string(what) + ": " + db_message(db, SQLITE_ERROR), path);
}
}  // namespace

void Database::Closer::operator()(sqlite3* db) const { sqlite3_close_v2(db); }
void Statement::Finalizer::operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }

Result<Database> Database::open(const std::string& path, int flags, const std::string& uri) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(uri.empty() ? path.c_str() : uri.c_str(), &raw, flags, nullptr);
  Database db;
  db.db_.reset(raw);
  db.path_ = path;
  if (rc != SQLITE_OK) {
    return make_error(ErrorCode::database, "cannot open database: " + db_message(raw, rc), path);
  }
  sqlite3_extended_result_codes(raw, 1);
  return db;
}

Status Database::exec(std::string_view sql) {
  const std::string text(sql);
  char* err = nullptr;
  const int rc = sqlite3_exec(db_.get(), text.c_str(), nullptr, nullptr, &err);
  if (rc == SQLITE_OK) return {};
  sqlite3_free(err);
  return make_error(ErrorCode::database, db_message(db_.get(), rc), path_);
}

Result<Statement> Database::prepare(std::string_view sql) const {
  sqlite3_stmt* s = nullptr;
  if (sql.size() > static_cast<std::size_t>(INT_MAX)) return make_error(ErrorCode::internal, "SQL too long", path_);
  const int rc = sqlite3_prepare_v2(db_.get(), sql.data(), static_cast<int>(sql.size()), &s, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(s);
    return error("cannot prepare statement");
  }
  return Statement(db_.get(), path_, s);
}

Error Database::error(std::string_view what) const { return db_error(db_.get(), path_, what); }
Error Statement::error(std::string_view what) const { return db_error(db_, path_, what); }

std::int64_t Database::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_.get()); }

Status Statement::check_bind(int rc, int index) {
  if (rc == SQLITE_OK) return {};
  return error("cannot bind parameter " + std::to_string(index));
}

Status Statement::bind_int(int index, std::int64_t v) {
  return check_bind(sqlite3_bind_int64(stmt_.get(), index, v), index);
}
Status Statement::bind_double(int index, double v) {
  return check_bind(sqlite3_bind_double(stmt_.get(), index, v), index);
}
Status Statement::bind_text(int index, std::string_view v) {
  return check_bind(sqlite3_bind_text64(stmt_.get(), index, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8),
                    index);
}
Status Statement::bind_blob(int index, std::span<const unsigned char> v) {
  // A zero-length blob must still be a blob, not NULL: pass a non-null pointer.
  static const unsigned char empty = 0;
  return check_bind(sqlite3_bind_blob64(stmt_.get(), index, v.empty() ? &empty : v.data(), v.size(), SQLITE_TRANSIENT),
                    index);
}
Status Statement::bind_null(int index) { return check_bind(sqlite3_bind_null(stmt_.get(), index), index); }

Result<bool> Statement::step() {
  const int rc = sqlite3_step(stmt_.get());
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  Error e = error("statement failed");
  if ((rc & 0xff) == SQLITE_CONSTRAINT) e.code = ErrorCode::conflict;
  sqlite3_reset(stmt_.get());
  return e;
}

Status Statement::run() {
  for (;;) {
    SF_ASSIGN(const bool row, step());
    if (!row) return {};
  }
}

Status Statement::step_row() {
  SF_ASSIGN(const bool row, step());
  if (!row) return make_error(ErrorCode::internal, "query returned no row", path_);
  return {};
}

void Statement::reset() {
  sqlite3_reset(stmt_.get());
  sqlite3_clear_bindings(stmt_.get());
}

bool Statement::is_null(int col) const { return sqlite3_column_type(stmt_.get(), col) == SQLITE_NULL; }
std::int64_t Statement::column_int(int col) const { return sqlite3_column_int64(stmt_.get(), col); }
double Statement::column_double(int col) const { return sqlite3_column_double(stmt_.get(), col); }

std::string Statement::column_text(int col) const {
  const unsigned char* p = sqlite3_column_text(stmt_.get(), col);
  if (!p) return {};
  return std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_.get(), col)));
}

std::optional<std::string> Statement::column_optional_text(int col) const {
  if (is_null(col)) return std::nullopt;
  return column_text(col);
}

std::optional<std::int64_t> Statement::column_optional_int(int col) const {
  if (is_null(col)) return std::nullopt;
  return column_int(col);
}

std::span<const unsigned char> Statement::column_blob(int col) const {
  const void* p = sqlite3_column_blob(stmt_.get(), col);
  const int n = sqlite3_column_bytes(stmt_.get(), col);
  if (!p || n <= 0) return {};
  return {static_cast<const unsigned char*>(p), static_cast<std::size_t>(n)};
}

Result<Transaction> Transaction::begin(Database& db) {
  SF_TRY(db.exec("BEGIN IMMEDIATE"));
  return Transaction(&db);
}

Transaction::~Transaction() {
  if (db_) (void)db_->exec("ROLLBACK");
}

Status Transaction::commit() {
  Database* db = db_;
  db_ = nullptr;
  if (!db) return make_error(ErrorCode::internal, "transaction committed twice");
  Status st = db->exec("COMMIT");
  if (!st.ok()) (void)db->exec("ROLLBACK");
  return st;
}

Result<ReadTransaction> ReadTransaction::begin(const Database& db) {
  SF_ASSIGN(Statement st, db.prepare("BEGIN DEFERRED"));
  SF_TRY(st.run());
  return ReadTransaction(&db);
}

ReadTransaction::~ReadTransaction() {
  if (!db_) return;
  if (auto st = db_->prepare("COMMIT"); st.ok()) (void)st->run();
}

}  // namespace stylefill::corpus::sql
