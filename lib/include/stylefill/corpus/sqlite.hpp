#pragma once
// Thin RAII wrappers over the SQLite C API: a connection, a prepared statement with
// typed binding, and an IMMEDIATE transaction that rolls back unless committed.
// Every failure comes back as an Error naming the database file.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "stylefill/base/result.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace stylefill::corpus::sql {

class Statement;

// One connection. Movable, not copyable; closes on destruction.
class Database {
 public:
  // sqlite3_open_v2 with `flags` (SQLITE_OPEN_*), extended result codes on. `uri`,
  // when given, is what is opened (with SQLITE_OPEN_URI); `path` names it in errors.
  static Result<Database> open(const std::string& path, int flags, const std::string& uri = {});

  sqlite3* handle() const { return db_.get(); }
  const std::string& path() const { return path_; }

  // Runs SQL without parameters (DDL, PRAGMA, several statements separated by ';').
  Status exec(std::string_view sql);
  Result<Statement> prepare(std::string_view sql) const;
  // A database Error: "<what>: <sqlite message>", naming the file.
  Error error(std::string_view what) const;
  std::int64_t last_insert_rowid() const;

 private:
  struct Closer {
    void operator()(sqlite3* db) const;
  };
  std::unique_ptr<sqlite3, Closer> db_;
  std::string path_;
};

// A prepared statement. Parameters are 1-based as in SQLite; columns are 0-based.
class Statement {
 public:
  // Binds a value by type: integers, floating point, text (string_view/string/const
  // char*), blobs (span of bytes), std::nullopt / std::optional<T> (NULL when empty).
  template <class T>
  Status bind(int index, const T& value);
  // Binds arguments to parameters 1..N in order.
  template <class... A>
  Status bind_all(const A&... args) {
    int i = 0;
    Status st;
    ((st.ok() ? (void)(st = bind(++i, args)) : (void)0), ...);
    return st;
  }

  // Advances: true when a row is ready, false when the statement is done.
  Result<bool> step();
  // Steps to completion, for statements that return no rows.
  Status run();
  // Steps once and requires a row (e.g. SELECT count(*)).
  Status step_row();
  // Ready for new bindings and a new run.
  void reset();

  bool is_null(int col) const;
  std::int64_t column_int(int col) const;
  double column_double(int col) const;
  std::string column_text(int col) const;  // "" for NULL
  std::optional<std::string> column_optional_text(int col) const;
  std::optional<std::int64_t> column_optional_int(int col) const;
  std::span<const unsigned char> column_blob(int col) const;  // valid until the next step/reset

 private:
  friend class Database;
  struct Finalizer {
    void operator()(sqlite3_stmt* s) const;
  };
  Statement(sqlite3* db, std::string path, sqlite3_stmt* s) : db_(db), path_(std::move(path)), stmt_(s) {}
  Error error(std::string_view what) const;
  Status check_bind(int rc, int index);
  Status bind_int(int index, std::int64_t v);
  Status bind_double(int index, double v);
  Status bind_text(int index, std::string_view v);
  Status bind_blob(int index, std::span<const unsigned char> v);
  Status bind_null(int index);
  sqlite3* db_;  // the connection's handle, stable when the Database object moves
  std::string path_;
  std::unique_ptr<sqlite3_stmt, Finalizer> stmt_;
};

// BEGIN IMMEDIATE (takes the write lock at once, so a busy database fails here after
// the busy timeout, not halfway through). Rolls back on destruction unless committed.
class Transaction {
 public:
  static Result<Transaction> begin(Database& db);
  Transaction(Transaction&& o) noexcept : db_(o.db_) { o.db_ = nullptr; }
  Transaction& operator=(Transaction&&) = delete;
  ~Transaction();
  Status commit();

 private:
  explicit Transaction(Database* db) : db_(db) {}
  Database* db_;
};

// A deferred read transaction: every read inside it sees one snapshot of the file (in
// WAL mode, the one at its first read), however many writers commit meanwhile. Ends
// on destruction; works on read-only connections.
class ReadTransaction {
 public:
  static Result<ReadTransaction> begin(const Database& db);
  ReadTransaction(ReadTransaction&& o) noexcept : db_(o.db_) { o.db_ = nullptr; }
  ReadTransaction& operator=(ReadTransaction&&) = delete;
  ~ReadTransaction();

 private:
  explicit ReadTransaction(const Database* db) : db_(db) {}
  const Database* db_;
};

template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

template <class T>
Status Statement::bind(int index, const T& value) {
  if constexpr (std::is_same_v<T, std::nullopt_t>) {
    return bind_null(index);
  } else if constexpr (is_optional<T>::value) {
    return value ? bind(index, *value) : bind_null(index);
  } else if constexpr (std::is_same_v<T, bool>) {
    return bind_int(index, value ? 1 : 0);
  } else if constexpr (std::is_integral_v<T>) {
    return bind_int(index, static_cast<std::int64_t>(value));
  } else if constexpr (std::is_floating_point_v<T>) {
    return bind_double(index, static_cast<double>(value));
  } else if constexpr (std::is_convertible_v<const T&, std::string_view>) {
    return bind_text(index, std::string_view(value));
  } else {
    return bind_blob(index, std::span<const unsigned char>(value));
  }
}

}  // namespace stylefill::corpus::sql
