#include "stylefill/enhance/merge.hpp"

#include <chrono>
#include <map>
#include <optional>

#include "jobs.hpp"
#include "stylefill/enhance/shard_file.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/corpus/lock.hpp"
#include "stylefill/enhance/plan.hpp"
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

// The merge job that wrote exactly this set (its plan and the corpus state it was
// planned on), if any: a repeated merge is then a no-op.
Result<bool> merged_before(const corpus::Corpus& corpus, const ShardHeader& h) {
  SF_ASSIGN(auto st, corpus.database().prepare(
                         "SELECT count(*) FROM jobs WHERE kind = 'enhance' AND status = 'done' "
                         "AND json_extract(config, '$.merged.plan_digest') = ?1 "
                         "AND json_extract(config, '$.merged.corpus_state') = ?2"));
  SF_TRY(st.bind_all(h.plan_digest, h.corpus_state));
  SF_TRY(st.step_row());
  return st.column_int(0) > 0;
}

// The checks on the files alone: build, agreement, coverage of indices and items.
Status check_set(const std::vector<ShardReader>& shards, const std::string& live_state,
                 std::vector<const ShardReader*>& by_index) {
  for (const ShardReader& s : shards) {
    const ShardHeader& h = s.header();
    if (h.tool_version != kVersion || h.git_commit != kGitCommit)
      return shard_error(ErrorCode::conflict, s,
                         "written by stylefill " + h.tool_version + " (" + h.git_commit + "), but this is " +
                             std::string(kVersion) + " (" + kGitCommit + "); rerun it with this build");
  }
  // Against the corpus first, so that the odd shard out is the one named.
  for (const ShardReader& s : shards)
    if (s.header().corpus_state != live_state)
      return shard_error(ErrorCode::conflict, s,
                         "it was planned on another corpus, or on this one before it changed (an import, enhance "
                         "or merge since); run the shards again");
  const ShardReader& first = shards.front();
  const ShardHeader& ref = first.header();
  for (const ShardReader& s : shards) {
    const ShardHeader& h = s.header();
    auto differs = [&](const std::string& what) {
      return shard_error(ErrorCode::conflict, s, "its " + what + " differs from that of " + describe(first));
    };
    if (h.count != ref.count) return differs("shard count (" + std::to_string(h.count) + " against " + std::to_string(ref.count) + ")");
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

// The neutral clip an item stylizes, as the corpus holds it.
struct Input {
  corpus::ClipRecord record;
  motion::SkeletonPtr skeleton;
  std::string skeleton_hash;
};

// A clip of the shard checked against its item and decoded: labels and name as the
// single run gives them, frames that match the content hash, provenance that names this
// clip, its input and the shards' settings. Returns the animation; `prov` gets the
// provenance with the merge's job id.
Result<motion::Animation> check_clip(const ShardReader& s, const ShardItem& it, ShardClip& c, const Input& in,
                                     std::int64_t job_id, nlohmann::json& prov) {
  const std::string at = "the clip of item " + std::to_string(it.seq) + " (" + c.name + ")";
  auto bad = [&](const std::string& why) { return shard_error(ErrorCode::validation, s, at + " " + why); };
  const std::string name = generated_name(in.record.name, it.style), take = generated_take(in.record.take);
  if (c.action != it.action || c.style != it.style || c.name != name || c.take != take)
    return bad("is labelled " + c.action + "/" + c.style + "/" + c.take + " '" + c.name + "', not " + it.action + "/" +
               it.style + "/" + take + " '" + name + "'");
  if (c.channel_count != in.skeleton->channel_count())
    return bad("has " + std::to_string(c.channel_count) + " channels; its input clip's skeleton has " +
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
  c.frames = std::move(stored.blob);
  if (!anim.ok()) return bad("does not match its content hash (the file is damaged); rerun the shard");
  prov = nlohmann::json::parse(c.provenance, nullptr, false);
  auto text_at = [&](const char* a, const char* b) -> std::string {
    if (!prov.is_object() || !prov.contains(a) || !prov[a].is_object() || !prov[a].contains(b) || !prov[a][b].is_string())
      return {};
    return prov[a][b].get<std::string>();
  };
  const bool derived = prov.is_object() && prov.contains("wasDerivedFrom") && prov["wasDerivedFrom"].is_object() &&
                       prov["wasDerivedFrom"].value("id", std::int64_t{0}) == it.input_id;
  const bool params = prov.is_object() && prov.contains("wasGeneratedBy") && prov["wasGeneratedBy"].is_object() &&
                      prov["wasGeneratedBy"].contains("parameters") &&
                      sha256_hex(prov["wasGeneratedBy"]["parameters"].dump()) == s.header().settings_hash;
  if (text_at("entity", "content_hash") != c.hash || text_at("entity", "name") != c.name ||
      text_at("entity", "take") != c.take || !derived || !params || !prov.contains("volatile") || !prov["volatile"].is_object())
    return bad("has provenance that does not name this clip, its input clip " + std::to_string(it.input_id) +
               " and the shards' settings");
  prov["volatile"]["job_id"] = job_id;
  return anim;
}

}  // namespace

Result<MergeReport> merge_shards(corpus::Corpus& corpus, std::span<const std::string> shard_paths) {
  const auto t0 = std::chrono::steady_clock::now();
  if (shard_paths.empty()) return make_error(ErrorCode::usage, "no shard files to merge");
  SF_ASSIGN(const corpus::WriterLock lock, corpus::WriterLock::acquire(corpus.path(), "merge"));
  std::vector<ShardReader> shards;
  for (const std::string& p : shard_paths) {
    SF_ASSIGN(ShardReader r, ShardReader::open(p));
    shards.push_back(std::move(r));
  }
  MergeReport report;
  report.shards = static_cast<int>(shards.size());
  // This very set merged before (by its plan and the state it was planned on), whatever
  // changed in the corpus since: nothing to do.
  SF_ASSIGN(const bool merged, merged_before(corpus, shards.front().header()));
  if (merged) {
    report.already_merged = true;
    return report;
  }
  SF_ASSIGN(const std::string state, corpus_state_digest(corpus));
  std::vector<const ShardReader*> by_index;
  SF_TRY(check_set(shards, state, by_index));
  const ShardHeader& ref = shards.front().header();
  const std::vector<ShardItem>& items = shards.front().items();
  if (items.empty() && ref.replaced_cells.empty() && ref.removed_clips.empty())
    return report;  // as a single run: no job when nothing to do

  SF_ASSIGN(corpus::sql::Transaction tx, corpus::sql::Transaction::begin(corpus.database()));
  SF_TRY(close_stale_jobs(corpus));
  nlohmann::json config = ref.job_config;
  config["shards"] = ref.count;
  config["merged"] = {{"plan_digest", ref.plan_digest}, {"corpus_state", ref.corpus_state}};
  SF_ASSIGN(report.job_id, start_job(corpus, config));
  SF_ASSIGN(report.clips_replaced, delete_generated(corpus, ref.replaced_cells));
  SF_ASSIGN(const int removed, delete_generated_ids(corpus, ref.removed_clips));
  report.clips_replaced += removed;
  std::map<std::int64_t, Input> inputs;
  std::map<std::pair<std::string, std::string>, int> cells;
  for (const ShardItem& it : items) {
    const ShardReader& s = *by_index[static_cast<std::size_t>(it.shard)];
    if (!inputs.count(it.input_id)) {
      // The record and its skeleton only: the input's frames are not needed here.
      SF_ASSIGN(corpus::ClipRecord rec, corpus.clip(it.input_id));
      if (rec.hash != it.input_hash)
        return shard_error(ErrorCode::conflict, s, "item " + std::to_string(it.seq) + " names clip " +
                                                       std::to_string(it.input_id) + " with another content hash");
      SF_ASSIGN(motion::SkeletonPtr skeleton, corpus.load_skeleton(rec.skeleton_id));
      std::string skeleton_hash = rec.skeleton_hash;
      inputs[it.input_id] = {std::move(rec), std::move(skeleton), std::move(skeleton_hash)};
    }
    SF_ASSIGN(ShardClip c, s.clip(it.seq));
    nlohmann::json prov;
    SF_ASSIGN(const motion::Animation anim, check_clip(s, it, c, inputs[it.input_id], report.job_id, prov));
    corpus::NewClip nc;
    nc.animation = &anim;
    nc.labels = {c.name, c.action, c.style, c.take};
    nc.origin = corpus::Origin::generated;
    nc.provenance = std::move(prov);
    nc.job_id = report.job_id;
    nc.frames_blob = &c.frames;
    nc.content_hash = c.hash;
    // A --refresh item replaces its take's stale clip (no other plan has a generated clip
    // at an item's take: an input with one is done).
    SF_ASSIGN(const int refreshed, delete_generated_take(corpus, nc.labels));
    report.clips_replaced += refreshed;
    SF_ASSIGN(const corpus::InsertOutcome out, corpus.insert_clip_in(tx, nc));
    if (out.duplicate)
      return shard_error(ErrorCode::conflict, s, "the clip of item " + std::to_string(it.seq) + " has the same content as " +
                                                     out.describe() + " of the corpus");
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
