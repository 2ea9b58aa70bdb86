#include "stylefill/enhance/library.hpp"

#include <optional>

#include "stylefill/base/sha256.hpp"

namespace stylefill::enhance {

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

Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings) {
  SF_ASSIGN(const std::vector<CapturedClip> captured, load_captured(corpus));
  return build_library(captured, settings, {}, corpus.path());
}

Result<std::string> neutral_style_of(const corpus::Corpus& corpus) {
  SF_ASSIGN(const std::optional<std::string> n, corpus.neutral_style());
  return n ? *n : std::string(corpus::kDefaultNeutralStyle);
}

}  // namespace stylefill::enhance
