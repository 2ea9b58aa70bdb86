#include "stylefill/enhance/library.hpp"

namespace stylefill::enhance {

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
  // One rotation reference for the whole library, so every DOF means the same in
  // every clip (a corpus of several skeletons is split by the caller).
  std::vector<const motion::Animation*> ptrs;
  for (const auto& a : anims) ptrs.push_back(&a);
  const motion::RotationReferencePtr reference = motion::rotation_reference(ptrs);
  std::vector<transfer::LibraryClip> out;
  out.reserve(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    const corpus::ClipRecord& rec = records[i];
    auto m = motion::decompose(anims[i], settings, reference);
    if (!m.ok()) {
      Error e = m.take_error();
      e.message = "clip " + std::to_string(rec.id) + " (" + rec.name + "): " + e.message;
      e.file = corpus.path();
      return e;
    }
    out.push_back({rec.id, rec.name, rec.action, rec.style, rec.hash,
                   std::make_shared<const motion::Motion>(std::move(m).value())});
  }
  return out;
}

Result<std::string> neutral_style_of(const corpus::Corpus& corpus) {
  SF_ASSIGN(const std::optional<std::string> n, corpus.neutral_style());
  return n ? *n : std::string(corpus::kDefaultNeutralStyle);
}

}  // namespace stylefill::enhance
