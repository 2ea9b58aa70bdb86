#include "stylefill/enhance/merge.hpp"

#include <chrono>
#include <map>
#include <optional>

#include "jobs.hpp"
#include "shard_file.hpp"
#include "stylefill/corpus/lock.hpp"
#include "stylefill/generated/version.hpp"

namespace stylefill::enhance {

namespace {

std::string describe(const ShardReader& s) {
  return s.path() + " (shard " + std::to_string(s.header().index) + "/" + std::to_string(s.header().count) + ")";
}

Error shard_error(ErrorCode code, const ShardReader& s, const std::string& why) {
  return make_error(code, "shard " + std::to_string(s.header().index) + "/" + std::to_string(s.header().count) +
                              ": " + why + "; nothing was merged",
                    s.path());
}

// Every clip of every shard already stored, as generated, under its labels and hash.
Result<bool> all_merged(const corpus::Corpus& corpus, const std::vector<ShardReader>& shards) {
  SF_ASSIGN(auto st, corpus.database().prepare(
                         "SELECT hash FROM clips WHERE action = ?1 AND style = ?2 AND take = ?3 AND origin = 'generated'"));
  for (const ShardReader& s : shards) {
    SF_ASSIGN(const std::vector<int> seqs, s.clip_seqs());
    for (int seq : seqs) {
      SF_ASSIGN(const ShardClip c, s.clip(seq));
      st.reset();
      SF_TRY(st.bind_all(c.action, c.style, c.take));
      SF_ASSIGN(const bool row, st.step());
      if (!row || st.column_text(0) != c.hash) return false;
    }
  }
  return true;
}

// The checks that need no corpus write: build, agreement, coverage of indices and items.
Status check_set(const std::vector<ShardReader>& shards, std::vector<const ShardReader*>& by_index) {
  const ShardReader& first = shards.front();
  const ShardHeader& ref = first.header();
  for (const ShardReader& s : shards) {
    const ShardHeader& h = s.header();
    if (h.tool_version != kVersion || h.git_commit != kGitCommit)
      return shard_error(ErrorCode::conflict, s,
                         "written by stylefill " + h.tool_version + " (" + h.git_commit + "), but this is " +
                             std::string(kVersion) + " (" + kGitCommit + "); rerun it with this build");
    auto differs = [&](const std::string& what) {
      return shard_error(ErrorCode::conflict, s, "its " + what + " differs from that of " + describe(first));
    };
    if (h.count != ref.count) return differs("shard count (" + std::to_string(h.count) + " against " + std::to_string(ref.count) + ")");
    if (h.corpus_state != ref.corpus_state) return differs("corpus state (it was planned on another corpus or a changed one)");
    if (h.settings_hash != ref.settings_hash) return differs("transfer settings");
    if (h.plan_digest != ref.plan_digest) return differs("plan (other styles, actions or options)");
  }
  by_index.assign(static_cast<std::size_t>(ref.count) + 1, nullptr);
  for (const ShardReader& s : shards) {
    const ShardReader*& slot = by_index[static_cast<std::size_t>(s.header().index)];
    if (slot) return shard_error(ErrorCode::usage, s, "given twice (also as " + slot->path() + ")");
    slot = &s;
  }
  std::string missing;
  for (int k = 1; k <= ref.count; ++k)
    if (!by_index[static_cast<std::size_t>(k)]) missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(ref.count);
  if (!missing.empty())
    return make_error(ErrorCode::usage, "shard " + missing + " missing: merge needs every shard of the set; nothing was merged",
                      first.path());
  for (const ShardReader& s : shards) {
    SF_ASSIGN(const std::vector<int> have, s.clip_seqs());
    std::vector<int> want;
    for (const ShardItem& it : first.items())
      if (it.shard == s.header().index) want.push_back(it.seq);
    for (int seq : have)
      if (!std::binary_search(want.begin(), want.end(), seq))
        return shard_error(ErrorCode::validation, s, "holds a clip for item " + std::to_string(seq) + ", which is not one of its items");
    for (int seq : want)
      if (!std::binary_search(have.begin(), have.end(), seq)) {
        const ShardItem& it = first.items()[static_cast<std::size_t>(seq)];
        return shard_error(ErrorCode::validation, s,
                           "has no clip for item " + std::to_string(seq) + " (" + it.action + "/" + it.style +
                               " from clip " + std::to_string(it.input_id) + "); rerun the shard");
      }
  }
  return {};
}

}  // namespace

Result<MergeReport> merge_shards(corpus::Corpus& corpus, std::span<const std::string> shard_paths) {
  const auto t0 = std::chrono::steady_clock::now();
  if (shard_paths.empty()) return make_error(ErrorCode::usage, "no shard files to merge");
  SF_ASSIGN(const corpus::WriterLock lock, corpus::WriterLock::acquire(corpus.path(), "merge"));
  SF_TRY(close_stale_jobs(corpus));
  std::vector<ShardReader> shards;
  for (const std::string& p : shard_paths) {
    SF_ASSIGN(ShardReader r, ShardReader::open(p));
    shards.push_back(std::move(r));
  }
  std::vector<const ShardReader*> by_index;
  SF_TRY(check_set(shards, by_index));
  const ShardHeader& ref = shards.front().header();
  const std::vector<ShardItem>& items = shards.front().items();
  for (std::size_t i = 0; i < items.size(); ++i)
    if (items[i].seq != static_cast<int>(i))
      return shard_error(ErrorCode::validation, shards.front(), "its items are not numbered 0.." + std::to_string(items.size() - 1));

  MergeReport report;
  report.shards = static_cast<int>(shards.size());
  SF_ASSIGN(const std::string state, corpus_state_digest(corpus));
  if (state != ref.corpus_state) {
    SF_ASSIGN(const bool merged, all_merged(corpus, shards));
    if (merged) {
      report.already_merged = true;
      return report;
    }
    return make_error(ErrorCode::conflict,
                      "the corpus changed since these shards were planned (an import, enhance or merge since); "
                      "run the shards again; nothing was merged",
                      corpus.path());
  }

  SF_ASSIGN(corpus::sql::Transaction tx, corpus::sql::Transaction::begin(corpus.database()));
  nlohmann::json config = ref.job_config;
  config["shards"] = ref.count;
  SF_ASSIGN(report.job_id, start_job(corpus, config));
  SF_ASSIGN(report.clips_replaced, delete_generated(corpus, ref.replaced_cells));
  struct Input {
    motion::SkeletonPtr skeleton;
    std::string skeleton_hash;
  };
  std::map<std::int64_t, Input> inputs;
  std::map<std::pair<std::string, std::string>, int> cells;
  for (const ShardItem& it : items) {
    const ShardReader& s = *by_index[static_cast<std::size_t>(it.shard)];
    if (!inputs.count(it.input_id)) {
      SF_ASSIGN(const corpus::StoredFrames in, corpus.read_frames(it.input_id));
      if (in.hash != it.input_hash)
        return shard_error(ErrorCode::conflict, s, "item " + std::to_string(it.seq) + " names clip " +
                                                       std::to_string(it.input_id) + " with another content hash");
      inputs[it.input_id] = {in.skeleton, in.skeleton_hash};
    }
    SF_ASSIGN(ShardClip c, s.clip(it.seq));
    const std::string at = "the clip of item " + std::to_string(it.seq) + " (" + c.name + ")";
    if (c.action != it.action || c.style != it.style)
      return shard_error(ErrorCode::validation, s, at + " is labelled " + c.action + "/" + c.style + ", not " + it.action + "/" + it.style);
    const Input& in = inputs[it.input_id];
    if (c.channel_count != in.skeleton->channel_count())
      return shard_error(ErrorCode::validation, s, at + " has " + std::to_string(c.channel_count) +
                                                       " channels; its input clip's skeleton has " +
                                                       std::to_string(in.skeleton->channel_count()));
    corpus::StoredFrames stored;
    stored.skeleton = in.skeleton;
    stored.skeleton_hash = in.skeleton_hash;
    stored.frame_time = c.frame_time;
    stored.frame_count = c.frame_count;
    stored.channel_count = c.channel_count;
    stored.blob = std::move(c.frames);
    stored.hash = c.hash;
    stored.database = s.path();
    auto anim = stored.decode();
    if (!anim.ok())
      return shard_error(ErrorCode::validation, s, at + ": its frames do not match its content hash (the file is damaged); rerun the shard");
    nlohmann::json prov = nlohmann::json::parse(c.provenance, nullptr, false);
    if (prov.is_discarded() || !prov.is_object() || !prov.contains("entity") || !prov["entity"].is_object() ||
        prov["entity"].value("content_hash", std::string()) != c.hash || !prov.contains("volatile"))
      return shard_error(ErrorCode::validation, s, at + ": its provenance is not valid JSON naming its content hash");
    prov["volatile"]["job_id"] = report.job_id;
    corpus::NewClip nc;
    nc.animation = &*anim;
    nc.labels = {c.name, c.action, c.style, c.take};
    nc.origin = corpus::Origin::generated;
    nc.provenance = std::move(prov);
    nc.job_id = report.job_id;
    nc.frames_blob = &stored.blob;
    nc.content_hash = c.hash;
    SF_ASSIGN(const corpus::InsertOutcome out, corpus.insert_clip_in(tx, nc));
    if (out.duplicate)
      return shard_error(ErrorCode::conflict, s, at + " has the same content as " + out.describe() + " of the corpus");
    ++report.clips_written;
    report.frames_written += c.frame_count;
    ++cells[{it.action, it.style}];
  }
  EnhanceReport counts;
  counts.cells_planned = counts.cells_filled = static_cast<int>(cells.size());
  counts.clips_written = report.clips_written;
  counts.clips_replaced = report.clips_replaced;
  counts.frames_written = report.frames_written;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  counts.seconds = report.seconds;
  SF_TRY(finish_job(corpus, report.job_id, "done", counts));
  SF_TRY(tx.commit());
  return report;
}

}  // namespace stylefill::enhance
