// Fuzz target: the analysis cache's payload codecs (library/analysis_cache.hpp), which
// read rows of a corpus file that anyone may have written, checksum and all. The input
// is a DOF payload for one fixed clip (a procedural walk, 1 s at 30 fps, decomposed
// around its own mean), or, after a leading 'R', reference sums.
// Properties: an accepted DOF payload passes motion::validate, composes without fault,
// and encodes back to exactly the input (the codec has one spelling per Motion); an
// accepted reference state encodes back to the input and gives a finite reference.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fuzz_check.hpp"
#include "stylefill/library/analysis_cache.hpp"
#include "stylefill/motion/procedural.hpp"

namespace {

using namespace stylefill;

const library::MotionHeader& header() {
  static const library::MotionHeader h = [] {
    const motion::Motion m = *motion::decompose(*motion::procedural_action("walk", 1.0, 30, 3), {});
    return library::MotionHeader{m.skeleton, m.frame_count, m.frame_time, m.settings, m.reference};
  }();
  return h;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const unsigned char> bytes(data, size);
  if (!bytes.empty() && bytes[0] == 'R') {
    const auto state = library::decode_reference_state(bytes.subspan(1));
    if (!state.ok()) return 0;
    FUZZ_CHECK(library::encode_reference_state(*state) ==
               std::vector<unsigned char>(bytes.begin() + 1, bytes.end()));
    const auto ref = motion::RotationReferenceBuilder(*state).finish();
    for (const auto& q : ref->joint) FUZZ_CHECK(q.coeffs().allFinite());
    return 0;
  }
  const auto m = library::decode_motion(bytes, header());
  if (!m.ok()) return 0;
  FUZZ_CHECK_MSG(motion::validate(*m).ok(), motion::validate(*m).error().message);
  FUZZ_CHECK(library::encode_motion(*m) == std::vector<unsigned char>(bytes.begin(), bytes.end()));
  const motion::Animation a = motion::compose(*m);
  FUZZ_CHECK(a.values.size() == static_cast<std::size_t>(a.skeleton->channel_count()) * a.frame_count);
  return 0;
}
