#pragma once
// Where a fill's clips go (private to enhance/): the corpus, or the file of one shard.
// The runner stylizes and calls the sink the same way for both; what differs (a job
// record and --regenerate's deletes, or a shard file renamed into place when complete)
// is here. write() runs on the writer thread, the others on the caller's (the writer
// is not running then).

#include <memory>
#include <span>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/run.hpp"
#include "stylefill/enhance/shard_file.hpp"

namespace stylefill::enhance {

// One generated clip, encoded and hashed, with its provenance.
struct GeneratedClip {
  int seq = 0;  // its place in the plan's write order
  corpus::ClipLabels labels;
  const motion::Animation* animation = nullptr;
  std::vector<unsigned char>* frames = nullptr;  // encode_frames(*animation); a sink may take it
  std::string content_hash;
  std::string provenance;  // the document as JSON text (ProvenanceWriter)
  std::string source_name;  // the neutral clip it was made from (for errors)
};

class ClipSink {
 public:
  virtual ~ClipSink() = default;
  // Before the first clip: records the run (a corpus job; `report.job_id`). With
  // --regenerate, the first write() makes room (`report.clips_replaced`, set in the
  // report given here once the deletes are committed); `report` outlives the sink.
  virtual Status begin(EnhanceReport& report) = 0;
  // Stores a round of clips in one commit, each whole or not at all: `stored` of them, a
  // prefix, are durable when it returns (all of them unless it fails; on a duplicate the
  // ones before it). One commit per round instead of one per clip: a crash loses at most
  // the round being written, which a rerun redoes.
  virtual Status write(std::span<GeneratedClip> clips, std::size_t& stored) = 0;
  // After the last clip (or with nothing to do, without begin()): the corpus job is
  // marked done or interrupted; a shard file appears unless interrupted.
  virtual Status finish(const EnhanceReport& report) = 0;
  // After a failure: the corpus job is marked failed; a shard file never appears.
  virtual void abandon(const EnhanceReport& report) = 0;
};

// Writes into `corpus` (held under its writer lock by the caller), job `options` describe.
std::unique_ptr<ClipSink> corpus_sink(corpus::Corpus& corpus, const EnhanceOptions& options, const Plan& plan);

// Writes a shard file (ShardWriter), created now so that an empty shard still counts.
Result<std::unique_ptr<ClipSink>> shard_sink(const std::string& path, const ShardHeader& header,
                                             const std::vector<ShardItem>& items);

}  // namespace stylefill::enhance
