#pragma once
// One writer per corpus at a time: `import` and `enhance` hold an exclusive flock(2)
// on "<db>.lock" for as long as they write. The kernel drops it when the process dies
// (even by SIGKILL), so a crash never leaves a stale lock; the file records the
// holder's pid and command for the message a refused run prints. Readers (coverage,
// plan, export, inspect, eval) take no lock: SQLite's WAL gives them a consistent
// snapshot while a writer commits.

#include <string>
#include <string_view>

#include "stylefill/base/result.hpp"

namespace stylefill::corpus {

class WriterLock {
 public:
  // Takes the lock for `command` ("import", "enhance"), or fails at once: conflict
  // naming the command and pid that hold it and the lock file; io when the lock file
  // cannot be made (a read-only folder) or is not a regular file (a symbolic link is
  // never followed, so a planted link cannot make us truncate its target).
  static Result<WriterLock> acquire(const std::string& db_path, std::string_view command);
  WriterLock(WriterLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  WriterLock& operator=(WriterLock&&) = delete;
  ~WriterLock();

 private:
  explicit WriterLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace stylefill::corpus
