// Fuzz target: the BVH reader and what the corpus does with an accepted file.
// Properties: a rejected file gets an error with a line (and a column for parse
// errors); an accepted file writes back to text that reads to the same document
// (bit-exact numbers) and is a fixed point of read+write; under import's name rule, an
// accepted file's names pass joint_name_problem and come back from a write and a read
// under the rule, and its portable names are free of path syntax, one to one, and come
// back too, or the collision is refused naming both joints; its portable form
// (bvh/portable.hpp) is valid, idempotent and keeps every joint's world position; the builder accepts every
// document the reader accepts and gives it back; decompose/compose run on it; and the
// transfer pipeline (style database + stylize_clip, core and windowed) either refuses
// the clip with an error that is not `internal` or returns a finite clip of its length.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "stylefill/bvh/portable.hpp"
#include "stylefill/bvh/reader.hpp"
#include "stylefill/bvh/writer.hpp"
#include "stylefill/motion/builder.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/motion.hpp"
#include "stylefill/transfer/pipeline.hpp"

namespace {

using namespace stylefill;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_vec(const bvh::Vec3& a, const bvh::Vec3& b) {
  return same_bits(a[0], b[0]) && same_bits(a[1], b[1]) && same_bits(a[2], b[2]);
}

// Equal in everything but the source name and the line numbers; "" when equal,
// else what differs.
std::string difference(const bvh::BvhDocument& a, const bvh::BvhDocument& b) {
  if (a.joints.size() != b.joints.size())
    return "joint count " + std::to_string(a.joints.size()) + " vs " + std::to_string(b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    const bvh::BvhJoint& x = a.joints[i];
    const bvh::BvhJoint& y = b.joints[i];
    if (x.name != y.name) return "joint " + std::to_string(i) + " name '" + x.name + "' vs '" + y.name + "'";
    if (x.parent != y.parent) return "joint " + std::to_string(i) + " parent";
    if (!same_vec(x.offset, y.offset)) return "joint " + std::to_string(i) + " offset";
    if (x.channels != y.channels) return "joint " + std::to_string(i) + " channels";
    if (x.end_site.has_value() != y.end_site.has_value() || (x.end_site && !same_vec(*x.end_site, *y.end_site)))
      return "joint " + std::to_string(i) + " End Site";
  }
  if (!same_bits(a.frame_time, b.frame_time)) return "frame time";
  if (a.frame_count != b.frame_count) return "frame count";
  if (a.frames.size() != b.frames.size()) return "frame data size";
  for (std::size_t k = 0; k < a.frames.size(); ++k)
    if (!same_bits(a.frames[k], b.frames[k])) return "frame value " + std::to_string(k);
  return {};
}

void check_error(const Error& e, std::string_view text) {
  const long lines = std::count(text.begin(), text.end(), '\n') + 1;
  FUZZ_CHECK_MSG(e.file == "fuzz.bvh", e.to_string());
  FUZZ_CHECK_MSG(!e.message.empty(), e.to_string());
  FUZZ_CHECK_MSG(e.line >= 1 && e.line <= lines, e.to_string());
  if (e.code == ErrorCode::parse) FUZZ_CHECK_MSG(e.column >= 1, e.to_string());
}

// Import's name rule on `text`: what it accepts has storable names that come back from
// a write and a read under the rule, and its portable names (portable_clip) are
// bindable, distinct, each the image of one stored name, and come back too; a collision
// is refused naming both joints.
void check_import_names(std::string_view text) {
  bvh::ReaderLimits import;
  import.storable_joint_names = true;
  auto doc = bvh::read_bvh(text, "fuzz.bvh", import);
  if (!doc.ok()) return check_error(doc.error(), text);
  for (const auto& j : doc->joints) FUZZ_CHECK_MSG(bvh::joint_name_problem(j.name).empty(), j.name);
  auto stored = bvh::read_bvh(bvh::write_bvh(*doc), "stored.bvh", import);
  FUZZ_CHECK_MSG(stored.ok(), stored.ok() ? std::string() : stored.error().to_string());
  for (std::size_t i = 0; i < doc->joints.size(); ++i) FUZZ_CHECK(stored->joints[i].name == doc->joints[i].name);
  auto p = bvh::portable_clip(*doc);
  if (!p.ok()) {
    FUZZ_CHECK_MSG(p.error().code == ErrorCode::validation, p.error().to_string());
    FUZZ_CHECK_MSG(p.error().message.find("would both be named") != std::string::npos, p.error().to_string());
    return;
  }
  std::set<std::string> names;
  std::size_t renamed = 0;
  for (std::size_t i = 0; i < doc->joints.size(); ++i) {
    const std::string& name = p->doc.joints[i].name;
    FUZZ_CHECK(std::none_of(name.begin(), name.end(), bvh::is_binding_syntax));
    FUZZ_CHECK(names.insert(name).second);
    FUZZ_CHECK(name == bvh::portable_joint_name(doc->joints[i].name));
    if (name != doc->joints[i].name) {
      FUZZ_CHECK(renamed < p->renamed.size() && p->renamed[renamed].stored == doc->joints[i].name &&
                 p->renamed[renamed].portable == name);
      ++renamed;
    }
  }
  FUZZ_CHECK(renamed == p->renamed.size());
  auto back = bvh::read_bvh(bvh::write_bvh(p->doc), "portable.bvh", import);
  FUZZ_CHECK_MSG(back.ok(), back.ok() ? std::string() : back.error().to_string());
  for (std::size_t i = 0; i < doc->joints.size(); ++i) FUZZ_CHECK(back->joints[i].name == p->doc.joints[i].name);
}

// What enhance and `stylefill transfer` do with a captured clip: a style database with
// the clip as both the neutral and the styled take of one action, then the per-clip
// pipeline on it.
void transfer_clip(const motion::Animation& anim) {
  const motion::Animation* all[] = {&anim};
  const motion::RotationReferencePtr reference = motion::rotation_reference(all);
  for (const transfer::Method method : {transfer::Method::core, transfer::Method::windowed, transfer::Method::segmented}) {
    transfer::TransferSettings st;
    st.method = method;
    auto m = motion::decompose(anim, st.motion, reference);
    if (!m.ok()) return;
    const auto shared = std::make_shared<const motion::Motion>(std::move(m).value());
    std::vector<transfer::LibraryClip> clips = {{1, "neutral", "a", "neutral", "", shared, "skeleton", "001"},
                                                {2, "styled", "a", "style", "", shared, "skeleton", "002"}};
    spectral::FftPlans plans;
    auto db = transfer::StyleDb::build(std::move(clips), "neutral", "style", st, plans);
    if (!db.ok()) {
      FUZZ_CHECK_MSG(db.error().code != ErrorCode::internal, db.error().to_string());
      continue;
    }
    plans.prepare(anim.frame_count);
    transfer::Workspace ws(**db, plans, st);
    auto r = transfer::stylize_clip(anim, **db, st, plans, ws);
    if (!r.ok()) {
      FUZZ_CHECK_MSG(r.error().code != ErrorCode::internal, r.error().to_string());
      continue;
    }
    FUZZ_CHECK(r->animation.frame_count == anim.frame_count);
    FUZZ_CHECK(r->animation.values.size() == anim.values.size());
    for (double v : r->animation.values) FUZZ_CHECK(std::isfinite(v));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto doc = bvh::read_bvh(text, "fuzz.bvh");
  if (!doc.ok()) {
    check_error(doc.error(), text);
    return 0;
  }

  // Writer round trip: read(write(d)) == d, and write is then a fixed point.
  const std::string written = bvh::write_bvh(*doc);
  auto again = bvh::read_bvh(written, "rewritten.bvh");
  FUZZ_CHECK_MSG(again.ok(), again.ok() ? std::string() : again.error().to_string() + "\n" + written);
  const std::string diff = difference(*doc, *again);
  FUZZ_CHECK_MSG(diff.empty(), diff + "\n" + written);
  FUZZ_CHECK(bvh::write_bvh(*again) == written);
  check_import_names(text);

  // The runtime tier takes every document the reader accepts, and gives it back.
  auto anim = motion::build_animation(*doc);
  FUZZ_CHECK_MSG(anim.ok(), anim.ok() ? std::string() : anim.error().to_string());
  const std::string back = difference(motion::to_document(*anim), *doc);
  FUZZ_CHECK_MSG(back.empty(), back);

  // The portable export form: valid, portable, a fixed point, and the same world
  // positions under our FK and under an additive reader's (up to the 1e-10 relative
  // slack that lets a position channel count as constant).
  const bvh::BvhDocument portable = bvh::make_portable(*doc);
  FUZZ_CHECK_MSG(portable.validate().ok(), portable.validate().ok() ? std::string() : portable.validate().error().to_string());
  FUZZ_CHECK(bvh::is_portable(portable));
  FUZZ_CHECK(bvh::write_bvh(bvh::make_portable(portable)) == bvh::write_bvh(portable));
  auto panim = motion::build_animation(portable);
  FUZZ_CHECK_MSG(panim.ok(), panim.ok() ? std::string() : panim.error().to_string());
  {
    double scale = 1;
    for (const auto& j : doc->joints)
      for (double v : j.offset) scale = std::max(scale, std::fabs(v));
    for (double v : doc->frames) scale = std::max(scale, std::fabs(v));
    const double tol = 1e-9 * scale * static_cast<double>(doc->joints.size());
    const auto want = motion::world_positions(*anim), got = motion::world_positions(*panim);
    FUZZ_CHECK(want.size() == got.size());
    for (std::size_t i = 0; i < want.size(); ++i)
      if (want[i].allFinite()) FUZZ_CHECK_MSG((want[i] - got[i]).norm() <= tol, "portable moved a joint");
  }

  // The spectral split of an imported clip (enhance does this to every captured clip):
  // it may refuse a skeleton, but must not crash, and compose keeps the shape.
  auto m = motion::decompose(*anim);
  if (m.ok()) {
    const motion::Animation out = motion::compose(*m);
    FUZZ_CHECK(out.frame_count == anim->frame_count);
    FUZZ_CHECK(out.values.size() == anim->values.size());
    transfer_clip(*anim);
  }
  return 0;
}
