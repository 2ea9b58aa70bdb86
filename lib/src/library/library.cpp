#include "stylefill/library/library.hpp"

#include <algorithm>
#include <optional>
#include <set>

#include "stylefill/base/sha256.hpp"
#include "stylefill/library/import_references.hpp"

namespace stylefill::library {

std::string topology_key(const motion::Skeleton& sk) {
  Sha256 h;
  h.update("stylefill-topology-v1\n");
  for (int j = 0; j < sk.joint_count(); ++j) {
    h.update(sk.joint(j).name + "\n" + std::to_string(sk.parent(j)) + "\n");
    for (motion::Channel c : sk.channels(j)) h.update(bvh::channel_name(c));
    h.update("\n");
  }
  return h.hex();
}

Result<std::vector<CapturedClip>> load_captured(const corpus::Corpus& corpus) {
  corpus::ClipFilter filter;
  filter.origin = corpus::Origin::captured;
  SF_ASSIGN(std::vector<corpus::ClipRecord> records, corpus.list_clips(filter));
  corpus::sort_canonical(records);
  std::vector<CapturedClip> out;
  out.reserve(records.size());
  for (auto& rec : records) {
    SF_ASSIGN(motion::Animation anim, corpus.load_animation(rec.id));
    out.push_back({std::move(rec), std::move(anim)});
  }
  return out;
}

std::vector<std::size_t> reference_members(std::span<const std::size_t> members,
                                           const std::function<const std::string&(std::size_t)>& style_of,
                                           const std::string& neutral) {
  std::vector<std::size_t> out;
  for (std::size_t i : members)
    if (style_of(i) == neutral) out.push_back(i);
  if (out.empty()) out.assign(members.begin(), members.end());
  return out;
}

Result<std::vector<transfer::LibraryClip>> build_library(std::span<const CapturedClip> all,
                                                         const motion::MotionSettings& settings,
                                                         const std::string& neutral,
                                                         const std::function<bool(std::int64_t)>& keep,
                                                         const std::string& source) {
  std::vector<const CapturedClip*> clips;
  for (const auto& c : all)
    if (!keep || keep(c.record.id)) clips.push_back(&c);
  // One rotation reference per skeleton, so every DOF means the same in every clip.
  std::vector<std::string> topology(clips.size());
  std::map<std::string, std::vector<std::size_t>> by_skeleton;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    topology[i] = topology_key(*clips[i]->animation.skeleton);
    by_skeleton[topology[i]].push_back(i);
  }
  std::map<std::string, motion::RotationReferencePtr> references;
  for (const auto& [hash, members] : by_skeleton) {
    std::vector<const motion::Animation*> ptrs;
    for (std::size_t i : reference_members(members, [&](std::size_t k) -> const std::string& { return clips[k]->record.style; }, neutral))
      ptrs.push_back(&clips[i]->animation);
    references[hash] = motion::rotation_reference(ptrs);
  }
  // Decomposition is per clip and independent: in parallel, results kept in order.
  std::vector<std::optional<Result<motion::Motion>>> motions(clips.size());
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(clips.size()); ++i)
    motions[i] = motion::decompose(clips[i]->animation, settings, references.at(topology[i]));
  std::vector<transfer::LibraryClip> out;
  out.reserve(clips.size());
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const corpus::ClipRecord& rec = clips[i]->record;
    auto& m = *motions[i];
    if (!m.ok()) {
      Error e = m.take_error();
      e.message = "clip " + std::to_string(rec.id) + " (" + rec.name + "): " + e.message;
      e.file = source;
      return e;
    }
    out.push_back({rec.id, rec.name, rec.action, rec.style, rec.hash,
                   std::make_shared<const motion::Motion>(std::move(m).value()), topology[i], rec.take});
  }
  return out;
}

namespace {

// Clips read per round: SQLite serially, then checked and decoded in parallel. Bounds
// the frames held at once.
constexpr std::size_t kChunk = 64;

// Reads clips[begin, end) (SQLite on this thread), then checks their content hashes and
// decodes them in parallel: decoded[k - begin] is clip k.
Status read_chunk(const corpus::Corpus& corpus, const std::vector<std::int64_t>& ids, std::size_t begin,
                  std::size_t end, std::vector<motion::Animation>& decoded) {
  std::vector<corpus::StoredFrames> stored;
  stored.reserve(end - begin);
  for (std::size_t i = begin; i < end; ++i) {
    SF_ASSIGN(corpus::StoredFrames f, corpus.read_frames(ids[i]));
    stored.push_back(std::move(f));
  }
  std::vector<std::optional<Result<motion::Animation>>> out(stored.size());
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(stored.size()); ++i) out[i] = stored[i].decode();
  decoded.clear();
  for (auto& r : out) {
    if (!r->ok()) return r->take_error();
    decoded.push_back(std::move(*r).value());
  }
  return {};
}

}  // namespace

Result<std::unique_ptr<StagedLibrary>> StagedLibrary::open(const corpus::Corpus& corpus,
                                                           const motion::MotionSettings& settings,
                                                           const std::string& neutral, CacheMode cache,
                                                           std::size_t keep_bytes) {
  std::unique_ptr<StagedLibrary> lib(new StagedLibrary());
  lib->corpus_ = &corpus;
  lib->settings_ = settings;
  lib->neutral_ = neutral;
  if (cache != CacheMode::off) lib->cache_.emplace(corpus, cache);
  AnalysisCache* ac = lib->cache_ && lib->cache_->mode() != CacheMode::off ? &*lib->cache_ : nullptr;
  corpus::ClipFilter filter;
  filter.origin = corpus::Origin::captured;
  SF_ASSIGN(std::vector<corpus::ClipRecord> records, corpus.list_clips(filter));
  corpus::sort_canonical(records);
  // Each clip's topology, from its stored skeleton (no frames read).
  std::vector<std::string> topology(records.size());
  std::map<std::int64_t, std::string> topology_of_skeleton;
  std::map<std::string, std::vector<std::size_t>> by_topology;  // clip indices, canonical order
  for (std::size_t i = 0; i < records.size(); ++i) {
    auto [it, fresh] = topology_of_skeleton.try_emplace(records[i].skeleton_id);
    if (fresh) {
      SF_ASSIGN(const motion::SkeletonPtr sk, corpus.load_skeleton(records[i].skeleton_id));
      it->second = topology_key(*sk);
    }
    topology[i] = it->second;
    by_topology[topology[i]].push_back(i);
  }
  // Pass 1: the rotation reference of each topology from its neutral clips, one by one
  // in canonical order (as build_library averages them), so the bits are the same.
  // Cached sums over the same first clips are taken as they are, and only the clips
  // after them are read.
  std::map<std::string, motion::RotationReferenceBuilder> builders;
  std::vector<char> read(records.size(), 0);
  std::set<std::string> from_import;  // topologies whose sums an import wrote
  std::map<std::string, std::vector<std::size_t>> ref_members;  // by topology: the reference's clips
  for (const auto& [key, all_members] : by_topology) {
    const std::vector<std::size_t>& members = ref_members[key] = reference_members(
        all_members, [&](std::size_t i) -> const std::string& { return records[i].style; }, neutral);
    for (std::size_t i : members) read[i] = 1;
    std::optional<CachedReference> cached;
    if (ac) {
      SF_ASSIGN(cached, ac->find_reference(key));
    }
    std::size_t prefix = 0;
    SF_ASSIGN(const motion::SkeletonPtr sk, corpus.load_skeleton(records[members.front()].skeleton_id));
    if (cached && cached->state.joints != sk->joint_count()) cached.reset();  // not sums of this skeleton
    if (cached) {
      std::vector<std::pair<std::int64_t, std::string>> list;
      for (std::size_t i : members) list.emplace_back(records[i].id, records[i].hash);
      prefix = covered_prefix(*cached, list);
    }
    // DOF rows are stored once a fill finds the topology's clips as the last one left
    // them (the sums reused whole, and written by a fill): a fresh corpus, or one just
    // imported into, stores only the sums, since the next import would make its DOF
    // rows stale anyway. Sums an import wrote are written again as a fill's.
    if (prefix == members.size() && !cached->from_import) lib->admit_dofs_.insert(key);
    if (prefix > 0 && cached->from_import) from_import.insert(key);
    if (prefix > 0) builders.emplace(key, motion::RotationReferenceBuilder(std::move(cached->state)));
    for (std::size_t k = 0; k < prefix; ++k) read[members[k]] = 0;
    if (ac) ac->note_reference(static_cast<int>(members.size() - prefix), static_cast<int>(prefix));
  }
  // The clips the sums lack are read (their content hashes checked), decoded and added,
  // in canonical order. A clip whose sums are cached is not read here: what a fill takes from
  // the cache is keyed by the clip's content hash, and the frames of every clip it
  // decomposes are read and checked then.
  std::vector<std::int64_t> ids;
  std::vector<std::size_t> at;  // ids[k] is records[at[k]]
  std::size_t total = 0;
  for (std::size_t i = 0; i < records.size(); ++i)
    if (read[i]) {
      ids.push_back(records[i].id);
      at.push_back(i);
      total += static_cast<std::size_t>(records[i].frame_count) * records[i].channel_count * sizeof(double);
    }
  std::vector<motion::Animation> chunk;
  lib->kept_.resize(records.size());
  const bool keep = total <= keep_bytes;  // all or nothing: a large corpus keeps its memory bound
  for (std::size_t begin = 0; begin < ids.size(); begin += kChunk) {
    const std::size_t end = std::min(ids.size(), begin + kChunk);
    SF_TRY(read_chunk(corpus, ids, begin, end, chunk));
    for (std::size_t k = begin; k < end; ++k) {
      const std::size_t i = at[k];
      motion::Animation& a = chunk[k - begin];
      builders[topology[i]].add(a);
      if (keep) lib->kept_[i] = std::move(a);
    }
  }
  for (const auto& [key, b] : builders) {
    lib->references_[key] = b.finish();
    lib->reference_keys_[key] = dofs_key_prefix(settings, lib->references_[key].get());
    const std::vector<std::size_t>& members = ref_members.at(key);
    const bool extended = std::any_of(members.begin(), members.end(), [&](std::size_t i) { return read[i] != 0; });
    if (ac && ac->writes() && (extended || from_import.count(key))) {
      std::vector<std::pair<std::int64_t, std::string>> list;
      for (std::size_t i : members) list.emplace_back(records[i].id, records[i].hash);
      ac->stage_reference(key, {records[members.back()].id, static_cast<std::int64_t>(members.size()),
                                reference_digest(list), b.state()});
    }
  }
  for (std::size_t i = 0; i < records.size(); ++i) {
    const corpus::ClipRecord& rec = records[i];
    lib->clips_.push_back({rec.id, rec.name, rec.action, rec.style, rec.hash, nullptr, topology[i], rec.take});
    lib->records_.push_back({rec.skeleton_id, rec.frame_count, rec.frame_time});
  }
  SF_TRY(lib->decompose_where([&](const transfer::LibraryClip& c) { return c.style == neutral; }));
  return lib;
}

Status StagedLibrary::decompose_where(const std::function<bool(const transfer::LibraryClip&)>& which,
                                     const OnDecomposed& on_decomposed) {
  std::vector<std::size_t> wanted;
  for (std::size_t i = 0; i < clips_.size(); ++i)
    if (!clips_[i].motion && which(clips_[i])) wanted.push_back(i);
  // The clips whose DOFs are cached: rows read here in chunks, checked and decoded in
  // parallel. A damaged row joins the clips to decompose.
  std::vector<std::size_t> remaining;
  std::vector<std::string> keys(clips_.size());
  AnalysisCache* ac = cache_ && cache_->mode() != CacheMode::off ? &*cache_ : nullptr;
  if (ac) {
    for (std::size_t begin = 0; begin < wanted.size(); begin += kChunk) {
      const std::size_t end = std::min(wanted.size(), begin + kChunk);
      std::vector<std::optional<CacheRow>> rows(end - begin);
      std::vector<motion::SkeletonPtr> skeletons(end - begin);
      for (std::size_t k = begin; k < end; ++k) {
        transfer::LibraryClip& c = clips_[wanted[k]];
        keys[wanted[k]] = dofs_key(c.hash, reference_keys_.at(c.skeleton));
        SF_ASSIGN(rows[k - begin], ac->find_dofs(c.id, keys[wanted[k]]));
        if (rows[k - begin]) {
          SF_ASSIGN(skeletons[k - begin], corpus_->load_skeleton(records_[wanted[k]].skeleton_id));
        }
      }
      std::vector<std::optional<motion::Motion>> decoded(end - begin);
#pragma omp parallel for schedule(dynamic)
      for (int k = 0; k < static_cast<int>(end - begin); ++k) {
        if (!rows[k] || !AnalysisCache::verify(*rows[k])) continue;
        const std::size_t i = wanted[begin + k];
        auto m = decode_motion(rows[k]->payload, {skeletons[k], records_[i].frame_count, records_[i].frame_time,
                                                  settings_, references_.at(clips_[i].skeleton)});
        if (m.ok()) decoded[k] = std::move(m).value();
      }
      std::vector<transfer::LibraryClip*> done;
      for (std::size_t k = begin; k < end; ++k) {
        if (decoded[k - begin]) {
          ac->note_hit();
          clips_[wanted[k]].motion = std::make_shared<const motion::Motion>(std::move(*decoded[k - begin]));
          kept_[wanted[k]].reset();  // channels kept by open() are not needed any more
          done.push_back(&clips_[wanted[k]]);
        } else {
          if (rows[k - begin]) ac->note_damaged();
          remaining.push_back(wanted[k]);
        }
      }
      if (on_decomposed && !done.empty()) on_decomposed(done);
    }
  } else {
    remaining = wanted;
  }
  // The clips kept from open() first (no read), then the others in chunks.
  std::vector<std::size_t> todo, kept;
  std::vector<std::int64_t> ids;
  for (std::size_t i : remaining) {
    if (kept_[i]) {
      kept.push_back(i);
    } else {
      todo.push_back(i);
      ids.push_back(clips_[i].id);
    }
  }
  const std::size_t from_memory = kept.size();
  todo.insert(todo.begin(), kept.begin(), kept.end());
  ids.insert(ids.begin(), from_memory, 0);
  const bool writes = ac && ac->writes();
  std::vector<motion::Animation> chunk;
  for (std::size_t begin = 0, end = 0; begin < todo.size(); begin = end) {
    // Chunks of kept clips, then chunks read from the corpus.
    end = std::min(begin < from_memory ? from_memory : todo.size(), begin + kChunk);
    if (begin < from_memory) {
      chunk.clear();
      for (std::size_t k = begin; k < end; ++k) {
        chunk.push_back(std::move(*kept_[todo[k]]));
        kept_[todo[k]].reset();
      }
    } else {
      SF_TRY(read_chunk(*corpus_, ids, begin, end, chunk));
    }
    std::vector<std::optional<Result<motion::Motion>>> motions(end - begin);
    std::vector<std::vector<unsigned char>> payloads(end - begin);
    std::vector<std::string> checksums(end - begin);
#pragma omp parallel for schedule(dynamic)
    for (int k = 0; k < static_cast<int>(end - begin); ++k) {
      const transfer::LibraryClip& c = clips_[todo[begin + k]];
      motions[k] = motion::decompose(chunk[k], settings_, references_.at(c.skeleton));
      if (writes && admit_dofs_.count(c.skeleton) && motions[k]->ok()) {
        payloads[k] = encode_motion(motions[k]->value());
        checksums[k] = AnalysisCache::checksum(payloads[k]);
      }
    }
    std::vector<transfer::LibraryClip*> done;
    for (std::size_t k = 0; k < motions.size(); ++k) {
      transfer::LibraryClip& c = clips_[todo[begin + k]];
      if (!motions[k]->ok()) {
        Error e = motions[k]->take_error();
        e.message = "clip " + std::to_string(c.id) + " (" + c.name + "): " + e.message;
        e.file = corpus_->path();
        return e;
      }
      c.motion = std::make_shared<const motion::Motion>(std::move(*motions[k]).value());
      if (!payloads[k].empty()) ac->stage_dofs(c.id, keys[todo[begin + k]], std::move(payloads[k]), std::move(checksums[k]));
      done.push_back(&c);
    }
    if (on_decomposed && !done.empty()) on_decomposed(done);
  }
  return {};
}

std::size_t StagedLibrary::kept_clips() const {
  return static_cast<std::size_t>(std::count_if(kept_.begin(), kept_.end(), [](const auto& k) { return k.has_value(); }));
}

Status StagedLibrary::load(const std::string& style, const OnDecomposed& on_decomposed) {
  return decompose_where([&](const transfer::LibraryClip& c) { return c.style == style; }, on_decomposed);
}

void StagedLibrary::release(const std::string& style) {
  if (style == neutral_) return;  // every style needs them
  for (auto& c : clips_)
    if (c.style == style) {
      c.motion.reset();
      c.spectra.reset();
    }
}

Status StagedLibrary::load_all() {
  return decompose_where([](const transfer::LibraryClip&) { return true; });
}

Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings, CacheMode cache) {
  SF_ASSIGN(const std::string neutral, neutral_style_of(corpus));
  SF_ASSIGN(std::unique_ptr<StagedLibrary> lib,
            StagedLibrary::open(corpus, settings, neutral, cache == CacheMode::off ? cache : CacheMode::read));
  SF_TRY(lib->load_all());
  return lib->clips();
}

Result<std::string> neutral_style_of(const corpus::Corpus& corpus) {
  SF_ASSIGN(const std::optional<std::string> n, corpus.neutral_style());
  return n ? *n : std::string(corpus::kDefaultNeutralStyle);
}

}  // namespace stylefill::library
