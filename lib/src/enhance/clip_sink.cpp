#include "clip_sink.hpp"

#include <optional>

#include "jobs.hpp"

namespace stylefill::enhance {

namespace {

class CorpusSink final : public ClipSink {
 public:
  CorpusSink(corpus::Corpus& corpus, const EnhanceOptions& o, const Plan& plan) : corpus_(corpus), o_(o), plan_(plan) {}

  Status begin(EnhanceReport& report) override {
    SF_ASSIGN(job_, start_job(corpus_, job_config(o_)));
    report.job_id = job_;
    // --regenerate: the replaced cells' clips are deleted in the first round's
    // transaction, before its clips go in. The deletes then wait on no commit of their
    // own (on the writer thread, while the next round is stylized), and a run that
    // stores nothing leaves the clips it would have replaced.
    if (o_.filter.regenerate) to_replace_ = replaced_cells(plan_);
    // --refresh: the stale clips no input makes any more go with the first round (or at
    // finish() when there is none); each new clip replaces its take's stale clip in the
    // transaction that stores it, so a clip is always either the old one or the new one.
    if (o_.filter.refresh) to_remove_ = plan_.removed();
    report_ = &report;
    return {};
  }

  Status write(std::span<GeneratedClip> clips, std::size_t& stored) override {
    stored = 0;
    SF_ASSIGN(corpus::sql::Transaction tx, corpus::sql::Transaction::begin(corpus_.database()));
    int replaced = 0, removed = 0, refreshed = 0;
    if (!to_replace_.empty()) {
      SF_ASSIGN(replaced, delete_generated(corpus_, to_replace_));
    }
    if (!to_remove_.empty()) {
      SF_ASSIGN(removed, delete_generated_ids(corpus_, to_remove_));
    }
    std::optional<Error> duplicate;
    std::size_t n = 0;
    for (GeneratedClip& g : clips) {
      if (o_.filter.refresh) {
        // A clip refused as a duplicate must not have cost its take the old clip.
        SF_ASSIGN(const std::int64_t other, same_content_elsewhere(corpus_, g.content_hash, g.labels));
        if (other != 0) {
          duplicate = make_error(ErrorCode::conflict,
                                 "the clip generated for " + g.labels.action + "/" + g.labels.style + " from '" +
                                     g.source_name + "' has the same content as clip " + std::to_string(other) +
                                     "; nothing was written for it, and its take keeps its stale clip",
                                 corpus_.path());
          break;
        }
        SF_ASSIGN(const int gone, delete_generated_take(corpus_, g.labels));
        refreshed += gone;
      }
      corpus::NewClip nc;
      nc.animation = g.animation;
      nc.labels = g.labels;
      nc.origin = corpus::Origin::generated;
      nc.provenance_text = std::move(g.provenance);
      nc.job_id = job_;
      nc.frames_blob = g.frames;
      nc.content_hash = g.content_hash;
      SF_ASSIGN(const corpus::InsertOutcome out, corpus_.insert_clip_in(tx, nc));  // an error rolls the round back
      if (out.duplicate) {
        duplicate = make_error(ErrorCode::conflict,
                               "the clip generated for " + g.labels.action + "/" + g.labels.style + " from '" +
                                   g.source_name + "' has the same content as " + out.describe() +
                                   "; nothing was written for it",
                               corpus_.path());
        break;
      }
      ++n;
    }
    if (n == 0 && duplicate) return *duplicate;  // nothing stored: the deletes roll back too
    SF_TRY(tx.commit());
    stored = n;
    if (!to_replace_.empty()) {
      report_->clips_replaced = replaced;  // only once they are gone
      to_replace_.clear();
    }
    if (!to_remove_.empty()) {
      report_->clips_removed = removed;
      to_remove_.clear();
    }
    report_->clips_refreshed += refreshed;
    if (duplicate) return *duplicate;
    return {};
  }

  Status finish(const EnhanceReport& report) override {
    if (job_ == 0) return {};  // nothing was to be done: no job
    if (!to_remove_.empty() && !report.interrupted) {  // no round was written
      SF_ASSIGN(corpus::sql::Transaction tx, corpus::sql::Transaction::begin(corpus_.database()));
      SF_ASSIGN(report_->clips_removed, delete_generated_ids(corpus_, to_remove_));
      SF_TRY(tx.commit());
      to_remove_.clear();
    }
    return finish_job(corpus_, job_, report.interrupted ? "interrupted" : "done", report);
  }

  void abandon(const EnhanceReport& report) override {
    if (job_ != 0) (void)finish_job(corpus_, job_, "failed", report);
  }

 private:
  corpus::Corpus& corpus_;
  const EnhanceOptions& o_;
  const Plan& plan_;
  std::int64_t job_ = 0;
  std::vector<std::pair<std::string, std::string>> to_replace_;  // cells whose clips the first round deletes
  std::vector<std::int64_t> to_remove_;                           // refresh: stale clips the first round deletes
  EnhanceReport* report_ = nullptr;                               // begin()'s, for clips_replaced
};

class ShardSink final : public ClipSink {
 public:
  explicit ShardSink(std::unique_ptr<ShardWriter> file) : file_(std::move(file)) {}

  Status begin(EnhanceReport&) override { return {}; }  // no job, no deletes: the merge does those

  // The shard file is a temporary file until commit(): no durability per round to buy.
  Status write(std::span<GeneratedClip> clips, std::size_t& stored) override {
    stored = 0;
    for (GeneratedClip& g : clips) {
      SF_TRY(add(g));
      ++stored;
    }
    return {};
  }

 private:
  Status add(GeneratedClip& g) {
    ShardClip sc;
    sc.seq = g.seq;
    sc.name = g.labels.name;
    sc.action = g.labels.action;
    sc.style = g.labels.style;
    sc.take = g.labels.take;
    sc.frame_time = g.animation->frame_time;
    sc.frame_count = g.animation->frame_count;
    sc.channel_count = g.animation->skeleton->channel_count();
    sc.frames = std::move(*g.frames);
    sc.hash = g.content_hash;
    sc.provenance = std::move(g.provenance);
    return file_->add(sc);
  }

 public:
  // An interrupted shard leaves no file: it is simply run again.
  Status finish(const EnhanceReport& report) override { return report.interrupted ? Status{} : file_->commit(); }

  void abandon(const EnhanceReport&) override {}  // the temporary file goes with the writer

 private:
  std::unique_ptr<ShardWriter> file_;
};

}  // namespace

std::unique_ptr<ClipSink> corpus_sink(corpus::Corpus& corpus, const EnhanceOptions& options, const Plan& plan) {
  return std::make_unique<CorpusSink>(corpus, options, plan);
}

Result<std::unique_ptr<ClipSink>> shard_sink(const std::string& path, const ShardHeader& header,
                                             const std::vector<ShardItem>& items) {
  SF_ASSIGN(std::unique_ptr<ShardWriter> file, ShardWriter::create(path, header, items));
  return std::unique_ptr<ClipSink>(std::make_unique<ShardSink>(std::move(file)));
}

}  // namespace stylefill::enhance
