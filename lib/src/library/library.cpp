#include "stylefill/library/library.hpp"

#include <algorithm>
#include <optional>

#include "stylefill/base/sha256.hpp"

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
  std::vector<CapturedClip> out;
  out.reserve(records.size());
  for (auto& rec : records) {
    SF_ASSIGN(motion::Animation anim, corpus.load_animation(rec.id));
    out.push_back({std::move(rec), std::move(anim)});
  }
  return out;
}

Result<std::vector<transfer::LibraryClip>> build_library(std::span<const CapturedClip> all,
                                                         const motion::MotionSettings& settings,
                                                         const std::function<bool(std::int64_t)>& keep,
                                                         const std::string& source) {
  std::vector<const CapturedClip*> clips;
  for (const auto& c : all)
    if (!keep || keep(c.record.id)) clips.push_back(&c);
  // One rotation reference per skeleton, so every DOF means the same in every clip.
  std::vector<std::string> topology(clips.size());
  std::map<std::string, std::vector<const motion::Animation*>> by_skeleton;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    topology[i] = topology_key(*clips[i]->animation.skeleton);
    by_skeleton[topology[i]].push_back(&clips[i]->animation);
  }
  std::map<std::string, motion::RotationReferencePtr> references;
  for (const auto& [hash, ptrs] : by_skeleton) references[hash] = motion::rotation_reference(ptrs);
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

// Reads and decodes clips[begin, end) in parallel; decoded[i - begin] for clip i.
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
                                                           const std::string& neutral, std::size_t keep_bytes) {
  std::unique_ptr<StagedLibrary> lib(new StagedLibrary());
  lib->corpus_ = &corpus;
  lib->settings_ = settings;
  lib->neutral_ = neutral;
  corpus::ClipFilter filter;
  filter.origin = corpus::Origin::captured;
  SF_ASSIGN(const std::vector<corpus::ClipRecord> records, corpus.list_clips(filter));
  std::vector<std::int64_t> ids;
  for (const auto& r : records) ids.push_back(r.id);
  // Pass 1: the rotation reference of each topology, clip by clip in id order (the
  // order build_library averages in), so the bits are the same.
  std::map<std::string, motion::RotationReferenceBuilder> builders;
  std::vector<std::string> topology(records.size());
  std::vector<motion::Animation> chunk;
  lib->kept_.resize(ids.size());
  std::size_t total = 0;
  for (const auto& r : records) total += static_cast<std::size_t>(r.frame_count) * r.channel_count * sizeof(double);
  const bool keep = total <= keep_bytes;  // all or nothing: a large corpus keeps its memory bound
  for (std::size_t begin = 0; begin < ids.size(); begin += kChunk) {
    const std::size_t end = std::min(ids.size(), begin + kChunk);
    SF_TRY(read_chunk(corpus, ids, begin, end, chunk));
    for (std::size_t i = begin; i < end; ++i) {
      motion::Animation& a = chunk[i - begin];
      topology[i] = topology_key(*a.skeleton);
      builders[topology[i]].add(a);
      if (keep) lib->kept_[i] = std::move(a);
    }
  }
  for (const auto& [key, b] : builders) lib->references_[key] = b.finish();
  for (std::size_t i = 0; i < records.size(); ++i) {
    const corpus::ClipRecord& rec = records[i];
    lib->clips_.push_back({rec.id, rec.name, rec.action, rec.style, rec.hash, nullptr, topology[i], rec.take});
  }
  SF_TRY(lib->decompose_where([&](const transfer::LibraryClip& c) { return c.style == neutral; }));
  return lib;
}

Status StagedLibrary::decompose_where(const std::function<bool(const transfer::LibraryClip&)>& which) {
  // The clips kept from open() first (no read), then the others in chunks.
  std::vector<std::size_t> todo, kept;
  std::vector<std::int64_t> ids;
  for (std::size_t i = 0; i < clips_.size(); ++i)
    if (!clips_[i].motion && which(clips_[i])) {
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
#pragma omp parallel for schedule(dynamic)
    for (int k = 0; k < static_cast<int>(end - begin); ++k)
      motions[k] = motion::decompose(chunk[k], settings_, references_.at(clips_[todo[begin + k]].skeleton));
    for (std::size_t k = 0; k < motions.size(); ++k) {
      transfer::LibraryClip& c = clips_[todo[begin + k]];
      if (!motions[k]->ok()) {
        Error e = motions[k]->take_error();
        e.message = "clip " + std::to_string(c.id) + " (" + c.name + "): " + e.message;
        e.file = corpus_->path();
        return e;
      }
      c.motion = std::make_shared<const motion::Motion>(std::move(*motions[k]).value());
    }
  }
  return {};
}

std::size_t StagedLibrary::kept_clips() const {
  return static_cast<std::size_t>(std::count_if(kept_.begin(), kept_.end(), [](const auto& k) { return k.has_value(); }));
}

Status StagedLibrary::load(const std::string& style) {
  return decompose_where([&](const transfer::LibraryClip& c) { return c.style == style; });
}

void StagedLibrary::release(const std::string& style) {
  if (style == neutral_) return;  // every style needs them
  for (auto& c : clips_)
    if (c.style == style) c.motion.reset();
}

Status StagedLibrary::load_all() {
  return decompose_where([](const transfer::LibraryClip&) { return true; });
}

Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings) {
  SF_ASSIGN(const std::string neutral, neutral_style_of(corpus));
  SF_ASSIGN(std::unique_ptr<StagedLibrary> lib, StagedLibrary::open(corpus, settings, neutral));
  SF_TRY(lib->load_all());
  return lib->clips();
}

Result<std::string> neutral_style_of(const corpus::Corpus& corpus) {
  SF_ASSIGN(const std::optional<std::string> n, corpus.neutral_style());
  return n ? *n : std::string(corpus::kDefaultNeutralStyle);
}

}  // namespace stylefill::library
