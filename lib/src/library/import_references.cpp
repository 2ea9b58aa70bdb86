#include "stylefill/library/import_references.hpp"

#include "stylefill/library/library.hpp"

namespace stylefill::library {

std::size_t covered_prefix(const CachedReference& cached, std::span<const std::pair<std::int64_t, std::string>> id_hash) {
  std::size_t prefix = 0;
  while (prefix < id_hash.size() && id_hash[prefix].first <= cached.last_id) ++prefix;
  if (static_cast<std::int64_t>(prefix) != cached.clips || reference_digest(id_hash.first(prefix)) != cached.digest)
    return 0;
  return prefix;
}

Result<ImportReferences> ImportReferences::begin(const corpus::Corpus& corpus) {
  ImportReferences out;
  corpus::ClipFilter filter;
  filter.origin = corpus::Origin::captured;
  SF_ASSIGN(const std::vector<corpus::ClipRecord> records, corpus.list_clips(filter));
  std::map<std::int64_t, std::string> topology_of_skeleton;
  for (const corpus::ClipRecord& rec : records) {
    auto [it, fresh] = topology_of_skeleton.try_emplace(rec.skeleton_id);
    if (fresh) {
      SF_ASSIGN(const motion::SkeletonPtr sk, corpus.load_skeleton(rec.skeleton_id));
      it->second = topology_key(*sk);
      out.topologies_[it->second].joints = sk->joint_count();
    }
    out.topologies_[it->second].clips.emplace_back(rec.id, rec.hash);
  }
  AnalysisCache cache(corpus, CacheMode::read);
  for (auto& [key, t] : out.topologies_) {
    SF_ASSIGN(std::optional<CachedReference> cached, cache.find_reference(key));
    t.tracked = cached && cached->state.joints == t.joints && covered_prefix(*cached, t.clips) == t.clips.size();
    if (t.tracked) t.builder = motion::RotationReferenceBuilder(std::move(cached->state));
  }
  return out;
}

ImportReferences ImportReferences::none() {
  ImportReferences out;
  out.enabled_ = false;
  return out;
}

void ImportReferences::add(const corpus::InsertOutcome& stored, const motion::Animation& animation) {
  if (!enabled_ || stored.duplicate) return;
  Topology& t = topologies_[topology_key(*animation.skeleton)];  // a new topology starts tracked, empty
  if (!t.tracked) return;
  if (!t.clips.empty() && stored.clip_id <= t.clips.back().first) {  // not the fill's order: leave it to the fill
    t.tracked = false;
    return;
  }
  t.builder.add(animation);
  t.clips.emplace_back(stored.clip_id, stored.hash);
  ++t.added;
}

Result<int> ImportReferences::finish(corpus::Corpus& corpus) {
  if (!enabled_) return 0;
  AnalysisCache cache(corpus, CacheMode::read_write);
  int added = 0;
  for (const auto& [key, t] : topologies_) {
    if (!t.tracked || t.added == 0) continue;
    cache.stage_reference(key, {t.clips.back().first, static_cast<std::int64_t>(t.clips.size()),
                                reference_digest(t.clips), t.builder.state(), true});
    added += t.added;
  }
  SF_TRY(write_cache_rows(corpus, cache.take_staged()));
  return added;
}

}  // namespace stylefill::library
