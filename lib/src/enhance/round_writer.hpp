#pragma once
// The fill's writer thread (private to enhance/): write rounds run one after another,
// in the order they were pushed, on a thread of their own, while the caller stylizes
// the next round. SQLite's work then overlaps the transfer's; the rows and their ids are
// those of writing in line, since the order is the same.

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

#include "stylefill/base/result.hpp"

namespace stylefill::enhance {

class RoundWriter {
 public:
  RoundWriter();
  ~RoundWriter();  // finish()
  RoundWriter(const RoundWriter&) = delete;
  RoundWriter& operator=(const RoundWriter&) = delete;

  // Queues a round; blocks while `max_waiting` rounds are already waiting. Returns the
  // first error of an earlier round, after which no round runs any more.
  Status push(std::function<Status()> round);
  // Waits until every queued round has run (or one failed) and stops the thread; the
  // first error. Later calls return the same.
  Status finish();

 private:
  void loop();
  static constexpr std::size_t max_waiting = 1;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::function<Status()>> waiting_;
  bool closing_ = false, stopped_ = false;
  std::optional<Error> error_;
  std::thread thread_;
};

}  // namespace stylefill::enhance
