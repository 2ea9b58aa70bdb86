#pragma once
// Errors as values. Every fallible function in lib/ returns Result<T> (or Status);
// only cmd/ turns an Error into an exit code. An Error names where it happened
// (file, 1-based line and column, 0 when unknown) and why, in plain language.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace stylefill {

// What kind of failure; cmd/ maps `usage` to exit 2, `interrupted` to 130, the rest to 1.
enum class ErrorCode {
  io,           // cannot open, read, write or rename a file
  parse,        // malformed input text (BVH, CSV, JSON)
  validation,   // well-formed but not acceptable (bad label, bone mismatch, limits)
  database,     // SQLite failure, corrupt/foreign/newer corpus
  not_found,    // a named clip, style, action or file does not exist
  conflict,     // the operation would overwrite or duplicate something
  usage,        // the caller asked for something inconsistent (bad option values)
  interrupted,  // SIGINT/SIGTERM observed; work rolled back
  internal,     // a bug: an invariant that the code should have kept
};

// A failure with its location. `file` may be a path, a DB name or empty.
struct Error {
  ErrorCode code = ErrorCode::internal;
  std::string message;
  std::string file;
  int line = 0;
  int column = 0;

  // "file:line:column: message" with the parts that are known.
  std::string to_string() const {
    std::string out;
    if (!file.empty()) {
      out += file;
      if (line > 0) {
        out += ':' + std::to_string(line);
        if (column > 0) out += ':' + std::to_string(column);
      }
      out += ": ";
    }
    out += message;
    return out;
  }
};

inline Error make_error(ErrorCode code, std::string message, std::string file = {}, int line = 0,
                        int column = 0) {
  return Error{code, std::move(message), std::move(file), line, column};
}

// Either a value or an Error. Access the value only after checking ok().
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}
  Result(Error error) : v_(std::move(error)) {}

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { assert(ok()); return std::get<0>(v_); }
  const T& value() const& { assert(ok()); return std::get<0>(v_); }
  T&& value() && { assert(ok()); return std::get<0>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const { assert(!ok()); return std::get<1>(v_); }
  Error&& take_error() { assert(!ok()); return std::get<1>(std::move(v_)); }

 private:
  std::variant<T, Error> v_;
};

// Result of an operation with no value.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), failed_(true) {}
  static Status success() { return {}; }

  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const Error& error() const { assert(failed_); return error_; }
  Error&& take_error() { assert(failed_); return std::move(error_); }

 private:
  Error error_;
  bool failed_ = false;
};

}  // namespace stylefill

// Propagate a failed Status/Result from the current function.
#define SF_TRY(expr)                                   \
  do {                                                 \
    auto sf_try_tmp_ = (expr);                         \
    if (!sf_try_tmp_.ok()) return sf_try_tmp_.take_error(); \
  } while (0)

#define SF_CONCAT_INNER(a, b) a##b
#define SF_CONCAT(a, b) SF_CONCAT_INNER(a, b)
// Declare `decl` from a Result's value or return its Error.
#define SF_ASSIGN(decl, expr) SF_ASSIGN_IMPL(SF_CONCAT(sf_res_, __LINE__), decl, expr)
#define SF_ASSIGN_IMPL(tmp, decl, expr)       \
  auto tmp = (expr);                          \
  if (!tmp.ok()) return tmp.take_error();     \
  decl = std::move(tmp).value()
