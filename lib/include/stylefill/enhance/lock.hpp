#pragma once
// One enhance per corpus at a time: an exclusive flock(2) on "<db>.lock". The kernel
// drops it when the process dies (even by SIGKILL), so a crash never leaves a stale
// lock; the file records the holder's pid for the message a second run prints.

#include <string>

#include "stylefill/base/result.hpp"

namespace stylefill::enhance {

class JobLock {
 public:
  // Takes the lock, or fails at once with ErrorCode::conflict naming the holder.
  static Result<JobLock> acquire(const std::string& db_path);
  JobLock(JobLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  JobLock& operator=(JobLock&&) = delete;
  ~JobLock();

 private:
  explicit JobLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace stylefill::enhance
