#include "round_writer.hpp"

namespace stylefill::enhance {

RoundWriter::RoundWriter() : thread_([this] { loop(); }) {}

RoundWriter::~RoundWriter() { (void)finish(); }

Status RoundWriter::push(std::function<Status()> round) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return waiting_.size() < max_waiting || error_; });
  if (error_) return *error_;
  waiting_.push_back(std::move(round));
  changed_.notify_all();
  return {};
}

Status RoundWriter::finish() {
  {
    std::unique_lock lock(mutex_);
    closing_ = true;
    changed_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  std::unique_lock lock(mutex_);
  if (error_) return *error_;
  return {};
}

void RoundWriter::loop() {
  for (;;) {
    std::function<Status()> round;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return !waiting_.empty() || closing_; });
      if (waiting_.empty() || error_) {
        if (closing_) return;
        continue;
      }
      round = std::move(waiting_.front());
      waiting_.pop_front();
      changed_.notify_all();  // room for the next push
    }
    Status st = round();
    if (!st.ok()) {
      std::unique_lock lock(mutex_);
      error_ = st.take_error();
      waiting_.clear();
      changed_.notify_all();
    }
  }
}

}  // namespace stylefill::enhance
