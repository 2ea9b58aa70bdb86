#include "stylefill/library/import_references.hpp"

#include <array>

#include "stylefill/library/library.hpp"

namespace stylefill::library {

std::size_t covered_prefix(const CachedReference& cached, std::span<const std::pair<std::int64_t, std::string>> id_hash) {
  if (cached.clips <= 0 || static_cast<std::size_t>(cached.clips) > id_hash.size()) return 0;
  const auto prefix = id_hash.first(static_cast<std::size_t>(cached.clips));
  if (prefix.back().first != cached.last_id || reference_digest(prefix) != cached.digest) return 0;
  return prefix.size();
}

Result<ImportReferences> ImportReferences::begin(const corpus::Corpus& corpus) {
  ImportReferences out;
  SF_ASSIGN(out.neutral_, neutral_style_of(corpus));
  corpus::ClipFilter filter;
  filter.origin = corpus::Origin::captured;
  SF_ASSIGN(std::vector<corpus::ClipRecord> records, corpus.list_clips(filter));
  corpus::sort_canonical(records);
  std::map<std::int64_t, std::string> topology_of_skeleton;
  std::map<std::string, std::vector<std::size_t>> members;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const corpus::ClipRecord& rec = records[i];
    auto [it, fresh] = topology_of_skeleton.try_emplace(rec.skeleton_id);
    if (fresh) {
      SF_ASSIGN(const motion::SkeletonPtr sk, corpus.load_skeleton(rec.skeleton_id));
      it->second = topology_key(*sk);
      out.topologies_[it->second].joints = sk->joint_count();
    }
    members[it->second].push_back(i);
  }
  AnalysisCache cache(corpus, CacheMode::read);
  for (auto& [key, t] : out.topologies_) {
    const std::vector<std::size_t> ref = reference_members(
        members[key], [&](std::size_t i) -> const std::string& { return records[i].style; }, out.neutral_);
    const bool neutral_based = records[ref.front()].style == out.neutral_;
    // The sums of the members the cache covers, in the mode they are in; the other mode
    // starts empty, which is right only for the neutral sums of a topology with none yet.
    Sums& cached_mode = neutral_based ? t.neutral : t.all;
    Sums& other_mode = neutral_based ? t.all : t.neutral;
    other_mode.tracked = !neutral_based;
    for (std::size_t i : ref) cached_mode.clips.emplace_back(records[i].id, records[i].hash);
    const corpus::ClipRecord& last = records[ref.back()];
    cached_mode.last = {last.name, last.action, last.style, last.take};
    SF_ASSIGN(std::optional<CachedReference> cached, cache.find_reference(key));
    cached_mode.tracked = cached && cached->state.joints == t.joints &&
                          covered_prefix(*cached, cached_mode.clips) == cached_mode.clips.size();
    if (cached_mode.tracked) cached_mode.builder = motion::RotationReferenceBuilder(std::move(cached->state));
  }
  return out;
}

ImportReferences ImportReferences::none() {
  ImportReferences out;
  out.enabled_ = false;
  return out;
}

void ImportReferences::Sums::add(const corpus::InsertOutcome& stored, const corpus::ClipLabels& labels,
                                 const motion::Animation& animation) {
  if (!tracked) return;
  std::array<std::string, 4> key{labels.name, labels.action, labels.style, labels.take};
  if (!clips.empty() && !(last < key)) {  // not after the summed clips in canonical order: left to the fill
    tracked = false;
    return;
  }
  builder.add(animation);
  clips.emplace_back(stored.clip_id, stored.hash);
  last = std::move(key);
  ++added;
}

void ImportReferences::add(const corpus::InsertOutcome& stored, const corpus::ClipLabels& labels,
                           const motion::Animation& animation) {
  if (!enabled_ || stored.duplicate) return;
  if (stored.replaced != 0) {  // a clip left some sums: every topology is left to the fill
    for (auto& [key, t] : topologies_) t.neutral.tracked = t.all.tracked = false;
    return;
  }
  Topology& t = topologies_[topology_key(*animation.skeleton)];  // a new topology starts tracked, empty
  if (labels.style == neutral_) t.neutral.add(stored, labels, animation);
  if (!t.neutral.clips.empty()) t.all.tracked = false;  // the neutral clips are the members now: all's sums are moot
  t.all.add(stored, labels, animation);
}

Result<int> ImportReferences::finish(corpus::Corpus& corpus) {
  if (!enabled_) return 0;
  AnalysisCache cache(corpus, CacheMode::read_write);
  int added = 0;
  for (const auto& [key, t] : topologies_) {
    const Sums& s = t.neutral.clips.empty() ? t.all : t.neutral;  // reference_members' choice
    if (!s.tracked || s.added == 0) continue;
    cache.stage_reference(key, {s.clips.back().first, static_cast<std::int64_t>(s.clips.size()),
                                reference_digest(s.clips), s.builder.state(), true});
    added += s.added;
  }
  SF_TRY(write_cache_rows(corpus, cache.take_staged()));
  return added;
}

}  // namespace stylefill::library
