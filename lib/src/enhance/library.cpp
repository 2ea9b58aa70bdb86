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

Result<std::vector<transfer::LibraryClip>> load_library(const corpus::Corpus& corpus,
                                                        const motion::MotionSettings& settings) {
  corpus::ClipFilter filter;
  filter.origin = corpus::Origin::captured;
  SF_ASSIGN(const std::vector<corpus::ClipRecord> records, corpus.list_clips(filter));
  std::vector<motion::Animation> anims;
  anims.reserve(records.size());
  for (const auto& rec : records) {
    SF_ASSIGN(motion::Animation anim, corpus.load_animation(rec.id));
    anims.push_back(std::move(anim));
  }
  // One rotation reference per skeleton, so every DOF means the same in every clip.
  std::vector<std::string> topology(records.size());
  std::map<std::string, std::vector<const motion::Animation*>> by_skeleton;
  for (std::size_t i = 0; i < records.size(); ++i) {
    topology[i] = topology_key(*anims[i].skeleton);
    by_skeleton[topology[i]].push_back(&anims[i]);
  }
  std::map<std::string, motion::RotationReferencePtr> references;
  for (const auto& [hash, ptrs] : by_skeleton) references[hash] = motion::rotation_reference(ptrs);
  // Decomposition is per clip and independent: in parallel, results kept in id order.
  std::vector<std::optional<Result<motion::Motion>>> motions(records.size());
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(records.size()); ++i)
    motions[i] = motion::decompose(anims[i], settings, references.at(topology[i]));
  std::vector<transfer::LibraryClip> out;
  out.reserve(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    const corpus::ClipRecord& rec = records[i];
    auto& m = *motions[i];
    if (!m.ok()) {
      Error e = m.take_error();
      e.message = "clip " + std::to_string(rec.id) + " (" + rec.name + "): " + e.message;
      e.file = corpus.path();
      return e;
    }
    out.push_back({rec.id, rec.name, rec.action, rec.style, rec.hash,
                   std::make_shared<const motion::Motion>(std::move(m).value()), topology[i], rec.take});
  }
  return out;
}

Result<std::string> neutral_style_of(const corpus::Corpus& corpus) {
  SF_ASSIGN(const std::optional<std::string> n, corpus.neutral_style());
  return n ? *n : std::string(corpus::kDefaultNeutralStyle);
}

}  // namespace stylefill::enhance
