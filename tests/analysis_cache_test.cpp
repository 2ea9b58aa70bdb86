// The persistent analysis cache (library/analysis_cache.hpp, schema version 2): a rerun
// reuses what did not change, a damaged or stale row is recomputed, an import extends
// the cached reference sums, and the bytes of a fill are the same with and without it.
#include <doctest/doctest.h>

#include <algorithm>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "db_support.hpp"
#include "enhance_support.hpp"
#include "stylefill/corpus/schema.hpp"
#include "stylefill/enhance/run.hpp"
#include "stylefill/library/analysis_cache.hpp"
#include "stylefill/library/import_references.hpp"
#include "stylefill/library/library.hpp"

namespace cache_test {

using namespace stylefill;
namespace fs = std::filesystem;

// Content hash per generated clip, by labels.
std::map<std::string, std::string> generated(const fs::path& db) {
  std::map<std::string, std::string> out;
  for (const auto& line : test::sql_column(db, "SELECT action || '/' || style || '/' || take || ' ' || hash FROM clips "
                                               "WHERE origin = 'generated'"))
    out[line.substr(0, line.find(' '))] = line.substr(line.find(' ') + 1);
  return out;
}

struct Fill {
  bool cache = true;
  bool regenerate = false;
  int threads = 2;
  double constant_epsilon = motion::MotionSettings{}.constant_epsilon;
  double blend_width = transfer::TransferSettings{}.blend_width;
};

enhance::EnhanceReport fill(const fs::path& db, const Fill& f = {}) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_write);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  enhance::EnhanceOptions o;
  o.threads = f.threads;
  o.analysis_cache = f.cache;
  o.filter.regenerate = f.regenerate;
  o.settings.motion.constant_epsilon = f.constant_epsilon;
  o.settings.blend_width = f.blend_width;
  auto r = enhance::run_enhance(*c, o);
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
  return std::move(r).value();
}

long long rows(const fs::path& db, const std::string& table) {
  return test::sql_count(db, "SELECT count(*) FROM " + table);
}

long long captured(const fs::path& db) { return test::sql_count(db, "SELECT count(*) FROM clips WHERE origin = 'captured'"); }

// The clips the rotation reference averages: the captured neutral ones.
long long members(const fs::path& db) {
  return test::sql_count(db, "SELECT count(*) FROM clips WHERE origin = 'captured' AND style = "
                             "(SELECT value FROM meta WHERE key = 'neutral_style')");
}

// The first reference of a library: its first decomposed clip's.
const motion::RotationReference& first_reference(const library::StagedLibrary& lib) {
  for (const auto& c : lib.clips())
    if (c.motion) return *c.motion->reference;
  FAIL("no clip decomposed");
  throw std::logic_error("unreachable");
}

std::string hex(std::span<const unsigned char> bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned char b : bytes) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

// One more neutral take of kick, stored as a captured clip (three new work items).
void import_extra_kick(const fs::path& db) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_write);
  REQUIRE(c.ok());
  const motion::Animation a = *motion::procedural_action("kick", 3.2, 30, 9);
  corpus::NewClip clip{&a, {"kick_neutral_009", "kick", "neutral", "009"}, corpus::Origin::captured, "", {}, {}};
  const auto r = c->insert_clip(clip);
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
}

TEST_CASE("analysis cache: the first fill stores the reference sums, the second the DOFs, the third reuses both, and the bytes never change") {
  test::TempDir dir("cache-rerun");
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  make_procedural_corpus(a, 1, 3.0, 2);
  fs::copy_file(a, b);
  const int n = static_cast<int>(captured(a)), m = static_cast<int>(members(a));

  const auto first = fill(a);
  CHECK(first.cache.dofs_hits == 0);
  CHECK(first.cache.dofs_computed == n);  // every style of the corpus has a hole to fill
  CHECK(first.cache.dofs_staged == 0);    // a corpus seen for the first time: the sums only
  CHECK(first.cache.reference_clips_read == m);
  CHECK(rows(a, "analysis_cache") == 0);
  CHECK(rows(a, "analysis_reference") == 1);

  const auto off = fill(b, {.cache = false});
  CHECK(off.cache.dofs_computed == 0);  // off: not even looked at
  CHECK(off.cache.reference_clips_read == 0);
  CHECK(rows(b, "analysis_reference") == 0);
  CHECK(generated(a) == generated(b));
  CHECK(generated(a).size() == 12);

  const auto second = fill(a, {.regenerate = true});
  CHECK(second.clips_replaced == 12);
  CHECK(second.cache.reference_clips_reused == m);
  CHECK(second.cache.reference_clips_read == 0);
  CHECK(second.cache.dofs_computed == n);
  CHECK(second.cache.dofs_staged == n);  // the clips as the last fill left them: worth storing
  CHECK(rows(a, "analysis_cache") == n);
  CHECK(generated(a) == generated(b));

  const auto third = fill(a, {.regenerate = true, .threads = 1});
  CHECK(third.cache.dofs_hits == n);
  CHECK(third.cache.dofs_computed == 0);
  CHECK(third.cache.dofs_staged == 0);
  CHECK(third.cache.reference_clips_reused == m);
  CHECK(generated(a) == generated(b));

  // A fill with nothing to do stores what it analysed too: the sums, then the neutral
  // clips' DOFs (the clips every plan reads).
  const auto idle = fill(b);
  CHECK(idle.clips_written == 0);
  CHECK(rows(b, "analysis_reference") == 1);
  CHECK(rows(b, "analysis_cache") == 0);
  fill(b);
  CHECK(rows(b, "analysis_cache") == 10);
}

TEST_CASE("library: a style loaded with on_decomposed hands it every clip once, from the cache or not, and what it keeps "
          "stays until released") {
  test::TempDir dir("keep-load");
  const fs::path a = dir.path / "a.db";
  make_procedural_corpus(a, 1, 3.0, 2);
  fill(a);
  fill(a, {.regenerate = true});  // stores every clip's DOFs
  for (const library::CacheMode mode : {library::CacheMode::off, library::CacheMode::read}) {
    CAPTURE(static_cast<int>(mode));
    auto c = corpus::Corpus::open(a.string(), corpus::OpenMode::read_only);
    REQUIRE(c.ok());
    auto lib = library::StagedLibrary::open(*c, {}, "neutral", mode);
    REQUIRE_MESSAGE(lib.ok(), lib.error().to_string());
    std::string style;
    std::vector<std::int64_t> want;
    for (const transfer::LibraryClip& x : (*lib)->clips())
      if (x.style != "neutral" && (style.empty() || x.style == style)) {
        style = x.style;
        want.push_back(x.id);
      }
    REQUIRE(!want.empty());
    transfer::SpectraLayouts on;
    for (const transfer::LibraryClip& x : (*lib)->clips())
      if (x.motion) on.layout = x.motion->dofs;  // a neutral clip's
    std::vector<std::int64_t> handed;
    spectral::FftPlans plans;
    const int hits_before = (*lib)->cache_counts().dofs_hits;  // the neutral clips', at open
    REQUIRE((*lib)->load(style, [&](std::span<transfer::LibraryClip* const> chunk) {
      for (const transfer::LibraryClip* x : chunk) {
        handed.push_back(x->id);
        CHECK_FALSE(x->motion->values.empty());  // decomposed
      }
      transfer::keep_spectra(chunk, on, plans, 1);
    }).ok());
    std::sort(handed.begin(), handed.end());
    std::sort(want.begin(), want.end());
    CHECK(handed == want);
    const int hits = (*lib)->cache_counts().dofs_hits - hits_before;
    CHECK(hits == (mode == library::CacheMode::read ? static_cast<int>(want.size()) : 0));
    for (const transfer::LibraryClip& x : (*lib)->clips()) {
      if (x.style != style) continue;
      REQUIRE(x.motion);
      CHECK(x.motion->values.empty());
      REQUIRE(x.spectra);
      CHECK(x.spectra->on_layout.n == x.motion->frame_count);
    }
    (*lib)->release(style);
    for (const transfer::LibraryClip& x : (*lib)->clips())
      if (x.style == style) CHECK((!x.motion && !x.spectra));
  }
}

TEST_CASE("analysis cache: a fill reads only the frames it uses, and checks every clip it reads") {
  test::TempDir dir("cache-reads");
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  make_procedural_corpus(a, 1, 3.0, 2);
  fill(a);
  fill(a, {.regenerate = true});  // stores every clip's DOFs
  const auto want = generated(a);
  const int n = static_cast<int>(captured(a));
  // A captured clip's frames replaced by bytes of the same length: SQLite's structure
  // and CHECKs hold (quick_check passes), only the content hash tells.
  const std::string id = test::sql_column(a, "SELECT min(id) FROM clips WHERE origin = 'captured'").front();
  test::exec_sql(a, "UPDATE clips SET frames = zeroblob(length(frames)) WHERE id = " + id);
  CHECK(test::sql_column(a, "PRAGMA quick_check") == std::vector<std::string>{"ok"});
  fs::copy_file(a, b);
  // Every clip's DOFs come from the cache: only the targets' frames are read (to
  // stylize them), the damaged learning clip's are not, and the bytes are the same.
  const auto warm = fill(a, {.regenerate = true});
  CHECK(warm.cache.dofs_hits == n);
  CHECK(warm.cache.reference_clips_read == 0);
  CHECK(generated(a) == want);
  // Without the cache, or once the clip's DOFs must be computed again, its frames are
  // read, and the fill refuses them by name.
  auto refused = [&](const fs::path& db, bool cache) {
    auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_write);
    REQUIRE(c.ok());
    enhance::EnhanceOptions o;
    o.analysis_cache = cache;
    o.filter.regenerate = true;
    const auto r = enhance::run_enhance(*c, o);
    REQUIRE_FALSE(r.ok());
    CHECK_MESSAGE(r.error().message.find("clip " + id + ": stored frames do not match the content hash") !=
                      std::string::npos,
                  r.error().to_string());
  };
  refused(b, false);
  test::exec_sql(b, "DELETE FROM analysis_cache WHERE clip_id = " + id);
  refused(b, true);
}

TEST_CASE("analysis cache: damaged or forged rows are detected, recomputed and replaced, and the bytes do not change") {
  test::TempDir dir("cache-damage");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  const int n = static_cast<int>(captured(db));
  fill(db);
  fill(db, {.regenerate = true});
  REQUIRE(rows(db, "analysis_cache") == n);
  const auto before = generated(db);
  const auto ids = test::sql_column(db, "SELECT clip_id FROM analysis_cache ORDER BY clip_id");
  REQUIRE(ids.size() >= 4);
  // A truncated payload, a payload with one byte changed (same length), a wrong checksum.
  test::exec_sql(db, "UPDATE analysis_cache SET payload = substr(payload, 1, length(payload) - 8) WHERE clip_id = " + ids[0]);
  test::exec_sql(db, "UPDATE analysis_cache SET payload = CAST(substr(payload, 1, 40) || "
                     "CASE WHEN substr(payload, 41, 1) = x'00' THEN x'01' ELSE x'00' END || substr(payload, 42) AS BLOB) "
                     "WHERE clip_id = " + ids[1]);
  test::exec_sql(db, "UPDATE analysis_cache SET checksum = '" + std::string(64, '0') + "' WHERE clip_id = " + ids[2]);
  // A forged row: another clip's DOFs under this clip's key, with a checksum that holds.
  // Only the codec's checks against the clip's record can refuse it.
  const motion::Motion other = *motion::decompose(*motion::procedural_action("wave", 1.7, 30, 5), {});
  const auto forged = library::encode_motion(other);
  test::exec_sql(db, "UPDATE analysis_cache SET payload = x'" + hex(forged) + "', checksum = '" +
                     library::AnalysisCache::checksum(forged) + "' WHERE clip_id = " + ids[3]);
  // The reference sums: a changed byte makes the row read as absent, so every clip is read.
  test::exec_sql(db, "UPDATE analysis_reference SET state = CAST(substr(state, 1, 20) || "
                     "CASE WHEN substr(state, 21, 1) = x'00' THEN x'01' ELSE x'00' END || substr(state, 22) AS BLOB)");
  const auto r = fill(db, {.regenerate = true});
  CHECK(r.cache.dofs_damaged == 4);
  CHECK(r.cache.dofs_computed == 4);
  CHECK(r.cache.dofs_hits == n - 4);
  CHECK(r.cache.reference_clips_read == members(db));
  CHECK(generated(db) == before);
  // The sums were rebuilt (stored again); the damaged rows are replaced once the next
  // fill finds the sums as this one left them.
  const auto again = fill(db, {.regenerate = true});
  CHECK(again.cache.reference_clips_reused == members(db));
  CHECK(again.cache.dofs_hits == n - 4);
  CHECK(again.cache.dofs_damaged == 4);
  CHECK(again.cache.dofs_staged == 4);
  const auto third = fill(db, {.regenerate = true});
  CHECK(third.cache.dofs_hits == n);
  CHECK(third.cache.dofs_damaged == 0);
  CHECK(generated(db) == before);
}

TEST_CASE("analysis cache: a setting the decomposition reads recomputes every row, and one it does not read reuses them") {
  test::TempDir dir("cache-settings");
  const fs::path db = dir.path / "c.db", fresh = dir.path / "fresh.db";
  make_procedural_corpus(db);
  fs::copy_file(db, fresh);
  const int n = static_cast<int>(captured(db));
  fill(db);
  fill(db, {.regenerate = true});
  const auto transfer_only = fill(db, {.regenerate = true, .blend_width = 0.75});
  CHECK(transfer_only.cache.dofs_hits == n);
  CHECK(transfer_only.cache.dofs_stale == 0);
  const auto motion_setting = fill(db, {.regenerate = true, .constant_epsilon = 1e-7});
  CHECK(motion_setting.cache.dofs_hits == 0);
  CHECK(motion_setting.cache.dofs_stale == n);
  CHECK(motion_setting.cache.dofs_staged == n);
  CHECK(motion_setting.cache.reference_clips_reused == members(db));  // the sums read no setting
  fill(fresh, {.cache = false, .constant_epsilon = 1e-7});
  CHECK(generated(db) == generated(fresh));  // the same bytes as without any cache
  // The rows now hold the new setting's analysis; going back recomputes again.
  const auto back = fill(db, {.regenerate = true});
  CHECK(back.cache.dofs_stale == n);
}

TEST_CASE("analysis cache: an import adds its clip to the cached reference sums, with the bits of a cold fill") {
  test::TempDir dir("cache-import");
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  make_procedural_corpus(a);
  fs::copy_file(a, b);
  const int n = static_cast<int>(captured(a)), m = static_cast<int>(members(a));
  fill(a);
  fill(a, {.regenerate = true});
  fill(b, {.cache = false});
  import_extra_kick(a);
  import_extra_kick(b);
  const auto r = fill(a);
  CHECK(r.clips_written == 3);
  // The new neutral clip sorts among the summed ones (kick before march): the sums are
  // recomputed from every neutral clip, in canonical order.
  CHECK(r.cache.reference_clips_reused == 0);
  CHECK(r.cache.reference_clips_read == m + 1);
  CHECK(r.cache.dofs_stale == n);  // the reference moved, so every clip's DOFs did
  CHECK(r.cache.dofs_computed == n + 1);
  CHECK(r.cache.dofs_staged == 0);  // just imported into: the sums only
  CHECK(test::sql_count(a, "SELECT clips FROM analysis_reference") == m + 1);
  fill(b, {.cache = false});
  CHECK(generated(a) == generated(b));
  // The extended sums give the reference of summing every clip again, bit for bit.
  {
    auto ca = corpus::Corpus::open(a.string(), corpus::OpenMode::read_only);
    auto cb = corpus::Corpus::open(b.string(), corpus::OpenMode::read_only);
    REQUIRE(ca.ok());
    REQUIRE(cb.ok());
    auto la = library::StagedLibrary::open(*ca, {}, "neutral", library::CacheMode::read);
    auto lb = library::StagedLibrary::open(*cb, {}, "neutral", library::CacheMode::off);
    REQUIRE(la.ok());
    REQUIRE(lb.ok());
    CHECK((*la)->cache_counts().reference_clips_reused == m + 1);
    const auto& ra = first_reference(**la);
    const auto& rb = first_reference(**lb);
    REQUIRE(ra.joint.size() == rb.joint.size());
    for (std::size_t j = 0; j < ra.joint.size(); ++j) CHECK(ra.joint[j].coeffs() == rb.joint[j].coeffs());
  }
  // A captured clip gone from below the cached sums: they no longer describe the corpus.
  for (const fs::path& db : {a, b})
    test::exec_sql(db, "PRAGMA foreign_keys = ON; DELETE FROM clips WHERE origin = 'captured' AND name = 'march_neutral_001'");
  CHECK(rows(a, "analysis_cache") == n - 1);  // the deleted clip's row went with it (ON DELETE CASCADE)
  const auto gone = fill(a, {.regenerate = true});
  CHECK(gone.cache.reference_clips_reused == 0);
  CHECK(gone.cache.reference_clips_read == m);
  fill(b, {.cache = false, .regenerate = true});
  CHECK(generated(a) == generated(b));
}

// Each joint's reference of a corpus's library (one topology), as quaternion coefficients.
std::vector<double> reference_bits(const fs::path& db, library::CacheMode mode) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  auto lib = library::StagedLibrary::open(*c, {}, "neutral", mode);
  REQUIRE_MESSAGE(lib.ok(), lib.error().to_string());
  std::vector<double> out;
  for (const auto& clip : (*lib)->clips()) {
    if (!clip.motion) continue;  // a styled clip: not decomposed until its style loads
    for (const auto& q : clip.motion->reference->joint)
      for (int k = 0; k < 4; ++k) out.push_back(q.coeffs()[k]);
    break;
  }
  return out;
}

// The clips of `src` stored into `db` through ImportReferences, as `stylefill import`
// does: clips [0, split) in one import, the rest in a second. With `disorder`, the
// second import hands a clip over twice (out of id order). Returns the clips the sums gained.
int import_with_references(const fs::path& src, const fs::path& db, std::size_t split, bool disorder = false) {
  auto s = corpus::Corpus::open(src.string(), corpus::OpenMode::read_only);
  REQUIRE(s.ok());
  auto records = s->list_clips({});
  REQUIRE(records.ok());
  corpus::sort_canonical(*records);  // as `stylefill import` stores files sorted by path
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::create);
  REQUIRE(c.ok());
  REQUIRE(c->set_neutral_style("neutral", false).ok());
  int gained = 0;
  for (const auto& [begin, end] : {std::pair<std::size_t, std::size_t>{0, split}, {split, records->size()}}) {
    auto refs = library::ImportReferences::begin(*c);
    REQUIRE_MESSAGE(refs.ok(), refs.error().to_string());
    std::optional<motion::Animation> last_neutral;
    corpus::InsertOutcome last_out;
    corpus::ClipLabels last_labels;
    for (std::size_t k = begin; k < end; ++k) {
      const corpus::ClipRecord& rec = (*records)[k];
      const auto anim = s->load_animation(rec.id);
      REQUIRE(anim.ok());
      const corpus::NewClip clip{&*anim, {rec.name, rec.action, rec.style, rec.take}, corpus::Origin::captured, "", {}, {}};
      const auto out = c->insert_clip(clip);
      REQUIRE_MESSAGE(out.ok(), out.error().to_string());
      refs->add(*out, clip.labels, *anim);
      if (rec.style == "neutral") {
        last_neutral = *anim;
        last_out = *out;
        last_labels = clip.labels;
      }
    }
    if (disorder && begin > 0 && last_neutral) refs->add(last_out, last_labels, *last_neutral);  // out of order
    const auto added = refs->finish(*c);
    REQUIRE_MESSAGE(added.ok(), added.error().to_string());
    gained += *added;
  }
  return gained;
}

// The neutral clips among the first `k` captured clips of `db` in canonical order.
int neutral_in_first(const fs::path& db, std::size_t k) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  auto records = c->list_clips({});
  REQUIRE(records.ok());
  corpus::sort_canonical(*records);
  int n = 0;
  for (std::size_t i = 0; i < k && i < records->size(); ++i) n += (*records)[i].style == "neutral";
  return n;
}

TEST_CASE("analysis cache: an import stores the reference sums, so the first fill reads no clip for them, with the bits of a cold fill") {
  test::TempDir dir("cache-import-sums");
  const fs::path src = dir.path / "src.db", off = dir.path / "off.db";
  make_procedural_corpus(src);
  fs::copy_file(src, off);
  const std::size_t n = static_cast<std::size_t>(captured(src));
  const int m = static_cast<int>(members(src));
  fill(off, {.cache = false});
  const std::vector<double> bits = reference_bits(src, library::CacheMode::off);

  for (const std::size_t split : {n, std::size_t{5}}) {
    CAPTURE(split);
    const fs::path a = dir.path / ("a" + std::to_string(split) + ".db");
    CHECK(import_with_references(src, a, split) == m);
    CHECK(test::sql_count(a, "SELECT clips FROM analysis_reference") == m);
    CHECK(reference_bits(a, library::CacheMode::read) == bits);
    const auto first = fill(a);
    CHECK(first.cache.reference_clips_read == 0);
    CHECK(first.cache.reference_clips_reused == m);
    CHECK(first.cache.dofs_staged == 0);  // just imported into: no DOF rows yet, as after a fill's own sums
    CHECK(generated(a) == generated(off));
    const auto second = fill(a, {.regenerate = true});
    CHECK(second.cache.reference_clips_read == 0);
    CHECK(second.cache.dofs_staged == static_cast<int>(n));  // the clips as the last fill left them
    CHECK(generated(a) == generated(off));
  }

  // A neutral clip handed over out of canonical order: that import leaves the sums as
  // they were (the first import's), and the fill reads the neutral clips after them.
  const fs::path d = dir.path / "disorder.db";
  const int first5 = neutral_in_first(src, 5);
  REQUIRE(first5 > 0);
  REQUIRE(first5 < m);
  CHECK(import_with_references(src, d, 5, true) == first5);
  CHECK(test::sql_count(d, "SELECT clips FROM analysis_reference") == first5);
  const auto disordered = fill(d);
  CHECK(disordered.cache.reference_clips_reused == first5);
  CHECK(disordered.cache.reference_clips_read == m - first5);
  CHECK(generated(d) == generated(off));

  // A corpus whose clips have no sums yet: an import does not start them from its own
  // clips (they would not be the whole topology's), and the fill reads every clip.
  const fs::path e = dir.path / "unsummed.db";
  make_procedural_corpus(e);
  {
    auto c = corpus::Corpus::open(e.string(), corpus::OpenMode::read_write);
    REQUIRE(c.ok());
    auto refs = library::ImportReferences::begin(*c);
    REQUIRE(refs.ok());
    const motion::Animation extra = *motion::procedural_action("kick", 3.2, 30, 9);
    const auto out = c->insert_clip({&extra, {"kick_neutral_009", "kick", "neutral", "009"}, corpus::Origin::captured, "", {}, {}});
    REQUIRE(out.ok());
    refs->add(*out, {"kick_neutral_009", "kick", "neutral", "009"}, extra);
    const auto added = refs->finish(*c);
    REQUIRE(added.ok());
    CHECK(*added == 0);
  }
  CHECK(rows(e, "analysis_reference") == 0);
  CHECK(fill(e).cache.reference_clips_read == m + 1);
}

TEST_CASE("analysis cache: the DOF codec gives the Motion back bit for bit and refuses what does not fit the clip") {
  const motion::Animation anim = *motion::procedural_action("walk", 1.0, 30, 3);
  const motion::Motion m = *motion::decompose(anim, {});
  const library::MotionHeader header{m.skeleton, m.frame_count, m.frame_time, m.settings, m.reference};
  const auto bytes = library::encode_motion(m);
  const auto back = library::decode_motion(bytes, header);
  REQUIRE_MESSAGE(back.ok(), back.error().to_string());
  CHECK(back->values == m.values);
  CHECK(back->dofs == m.dofs);
  CHECK(back->fixed_channels == m.fixed_channels);
  CHECK(back->fixed_begin == m.fixed_begin);
  CHECK(back->fixed_values == m.fixed_values);
  CHECK(back->path_a == m.path_a);
  CHECK(back->path_b == m.path_b);
  CHECK(back->heading == m.heading);
  CHECK(back->raw_first_frame == m.raw_first_frame);
  CHECK(back->root_joint == m.root_joint);
  CHECK(back->root_has_rotation == m.root_has_rotation);
  CHECK(back->root_has_translation == m.root_has_translation);
  CHECK(back->frame_time == m.frame_time);
  CHECK(back->frame_count == m.frame_count);
  CHECK(back->settings.up_axis == m.settings.up_axis);
  CHECK(back->reference == m.reference);
  CHECK(back->skeleton == m.skeleton);
  CHECK(library::encode_motion(*back) == bytes);
  CHECK(motion::validate(m).ok());
  // Truncated anywhere, or one byte too long: refused.
  for (std::size_t cut : {std::size_t{0}, std::size_t{5}, std::size_t{8}, bytes.size() / 2, bytes.size() - 1}) {
    CAPTURE(cut);
    CHECK_FALSE(library::decode_motion(std::span(bytes).first(cut), header).ok());
  }
  auto longer = bytes;
  longer.push_back(0);
  CHECK_FALSE(library::decode_motion(longer, header).ok());
  // Not this clip's: another frame count or time, other settings.
  auto other = header;
  other.frame_count += 1;
  CHECK_FALSE(library::decode_motion(bytes, other).ok());
  other = header;
  other.frame_time *= 2;
  CHECK_FALSE(library::decode_motion(bytes, other).ok());
  other = header;
  other.settings.constant_epsilon = 1e-6;
  CHECK_FALSE(library::decode_motion(bytes, other).ok());
  // Layouts compose would index out of bounds with: each refused by validate.
  const auto refused = [&](motion::Motion bad, const std::string& why) {
    CAPTURE(why);
    const auto e = library::decode_motion(library::encode_motion(bad), header);
    REQUIRE_FALSE(e.ok());
    CHECK(e.error().message.find(why) != std::string::npos);
  };
  motion::Motion bad = m;
  bad.dofs[0].joint = m.skeleton->joint_count();
  refused(bad, "the DOFs are not those");
  bad = m;
  for (auto& d : bad.dofs)
    if (d.kind == motion::DofKind::rotation_log && d.channel == 2) {
      d.channel = 1;  // a broken triple
      break;
    }
  refused(bad, "the DOFs are not those");
  bad = m;
  bad.heading.pop_back();
  refused(bad, "heading");
  bad = m;
  bad.fixed_channels.push_back(0);
  bad.fixed_begin.push_back(bad.fixed_values.size() + 1);
  bad.fixed_values.push_back(0.0);
  refused(bad, "fixed channels");
  bad = m;
  bad.values.pop_back();
  refused(bad, "DOF values");
  bad = m;
  bad.root_joint = -1;
  refused(bad, "an animated root without a root");
  bad = m;
  bad.values[bad.values.size() / 2] = std::numeric_limits<double>::quiet_NaN();
  refused(bad, "not finite");
  bad = m;
  bad.heading.back() = std::numeric_limits<double>::infinity();
  refused(bad, "not finite");
  // A clip where nothing moves has no DOFs and, as decompose leaves it, no reference.
  motion::Animation still = anim;
  for (int c = 0; c < still.skeleton->channel_count(); ++c) {
    const double v = still.at(c, 0);
    for (double& x : still.channel(c)) x = v;
  }
  const motion::Motion s = *motion::decompose(still, {}, m.reference);
  REQUIRE(s.root_joint == -1);
  CHECK(s.reference == nullptr);
  const auto sb = library::decode_motion(library::encode_motion(s), header);
  REQUIRE_MESSAGE(sb.ok(), sb.error().to_string());
  CHECK(sb->reference == nullptr);
  CHECK(sb->fixed_values == s.fixed_values);
  // Euler DOFs carry no reference either; every procedural action passes validate in
  // both rotation modes, and gives itself back.
  for (const std::string action : {"walk", "wave", "squat", "kick", "march"})
    for (const motion::RotationDofs mode : {motion::RotationDofs::log_map, motion::RotationDofs::euler}) {
      CAPTURE(action);
      motion::MotionSettings settings;
      settings.rotations = mode;
      const motion::Animation a = *motion::procedural_action(action, 1.2, 30, 7);
      const motion::Motion x = *motion::decompose(a, settings, m.reference);
      CHECK(motion::validate(x).ok());
      const auto y = library::decode_motion(library::encode_motion(x),
                                            {x.skeleton, x.frame_count, x.frame_time, settings, m.reference});
      REQUIRE_MESSAGE(y.ok(), y.error().to_string());
      CHECK(y->reference == x.reference);
      CHECK(y->values == x.values);
    }
  // The reference sums.
  motion::RotationReferenceBuilder builder;
  builder.add(anim);
  const auto state = library::encode_reference_state(builder.state());
  const auto decoded = library::decode_reference_state(state);
  REQUIRE(decoded.ok());
  motion::RotationReferenceBuilder again(*decoded);
  const motion::Animation more = *motion::procedural_action("walk", 1.5, 30, 4);
  again.add(more);
  builder.add(more);
  for (int j = 0; j < anim.skeleton->joint_count(); ++j)
    CHECK(again.finish()->joint[j].coeffs() == builder.finish()->joint[j].coeffs());
  CHECK_FALSE(library::decode_reference_state(std::span(state).first(state.size() - 1)).ok());
  // A header claiming a million joints in 16 bytes is refused before anything is allocated.
  std::vector<unsigned char> huge(state.begin(), state.begin() + 8);
  for (int i = 0; i < 8; ++i) huge.push_back(static_cast<unsigned char>((std::int64_t{1} << 20) >> (8 * i)));
  CHECK_FALSE(library::decode_reference_state(huge).ok());
}

TEST_CASE("analysis cache: a version 1 corpus is read without a cache, left untouched by readers, and upgraded when written") {
  test::TempDir dir("cache-v1");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  test::exec_sql(db, "DROP TABLE analysis_cache; DROP TABLE analysis_reference; DROP INDEX clips_record; PRAGMA user_version = 1");
  {
    auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
    REQUIRE_MESSAGE(c.ok(), c.error().to_string());
    CHECK(c->schema_version() == 1);
    CHECK_FALSE(c->has_analysis_cache());
    // A reader of a version 1 file: the library loads without the cache.
    const auto lib = library::load_library(*c, {});
    REQUIRE_MESSAGE(lib.ok(), lib.error().to_string());
    CHECK(lib->size() == static_cast<std::size_t>(captured(db)));
    const auto stats = library::cache_stats(*c);
    REQUIRE(stats.ok());
    CHECK(stats->dofs_rows == 0);
  }
  // A dry run, the cache's stats and --clear only read it: the file stays version 1, byte for byte.
  const std::string bytes = test::slurp(db);
  for (const auto& args : {std::vector<std::string>{"enhance", db.string(), "--dry-run", "--quiet"},
                           std::vector<std::string>{"cache", db.string()},
                           std::vector<std::string>{"cache", db.string(), "--clear"}}) {
    const auto run = test::run_cli(args, dir.path / "reader");
    CHECK_MESSAGE(run.code == 0, args[0] << ": " << run.err);
  }
  CHECK(test::slurp(db) == bytes);
  CHECK(test::sql_count(db, "PRAGMA user_version") == 1);
  const auto r = fill(db);
  CHECK(r.clips_written == 6);
  CHECK(test::sql_count(db, "PRAGMA user_version") == corpus::kSchemaVersion);
  CHECK(rows(db, "analysis_reference") == 1);
}

TEST_CASE("schema: a version 2 corpus is read as it is, and a writer adds the record index and keeps the cached rows") {
  test::TempDir dir("cache-v2");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  fill(db);
  fill(db, {.regenerate = true});  // stores the DOFs
  const auto want = generated(db);
  const long long n = captured(db);
  // Made like an existing user's file: 4 KiB pages (corpora before session 15), version 2.
  test::exec_sql(db, "PRAGMA journal_mode = DELETE; PRAGMA page_size = 4096; VACUUM; PRAGMA journal_mode = WAL");
  REQUIRE(test::sql_count(db, "PRAGMA page_size") == 4096);
  test::exec_sql(db, "DROP INDEX clips_record; PRAGMA user_version = 2");
  const std::string bytes = test::slurp(db);
  {
    auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
    REQUIRE_MESSAGE(c.ok(), c.error().to_string());
    CHECK(c->schema_version() == 2);
    CHECK(c->has_analysis_cache());
    const auto listed = c->list_clips({});
    REQUIRE(listed.ok());
    CHECK(static_cast<long long>(listed->size()) == test::sql_count(db, "SELECT count(*) FROM clips"));
  }
  CHECK(test::slurp(db) == bytes);  // a reader does not migrate
  const auto r = fill(db, {.regenerate = true});
  CHECK(test::sql_count(db, "PRAGMA user_version") == 3);
  CHECK(test::sql_count(db, "SELECT count(*) FROM sqlite_master WHERE name = 'clips_record'") == 1);
  CHECK(r.cache.dofs_hits == n);  // the migration left the cache as it was
  CHECK(generated(db) == want);
  CHECK(test::sql_count(db, "PRAGMA page_size") == 4096);  // an existing file keeps its pages
}

TEST_CASE("analysis cache: stylefill cache --stats and --clear, and a fill after --clear writes the same bytes") {
  test::TempDir dir("cache-cli");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  fill(db);
  fill(db, {.regenerate = true});
  const auto before = generated(db);
  const auto n = captured(db);
  const auto stats = test::run_cli({"cache", db.string(), "--json"}, dir.path / "stats");
  REQUIRE_MESSAGE(stats.code == 0, stats.err);
  const auto j = nlohmann::json::parse(stats.out);
  CHECK(j["dofs"]["rows"] == n);
  CHECK(j["dofs"]["bytes"].get<long long>() > 0);
  CHECK(j["references"]["rows"] == 1);
  CHECK(j["captured_clips"] == n);
  const auto cleared = test::run_cli({"cache", db.string(), "--clear", "--stats"}, dir.path / "clear");
  REQUIRE_MESSAGE(cleared.code == 0, cleared.err);
  CHECK(cleared.out.find("cleared the analysis cache") != std::string::npos);
  CHECK(cleared.out.find("DOFs of 0 of " + std::to_string(n) + " captured clips") != std::string::npos);
  CHECK(rows(db, "analysis_cache") == 0);
  CHECK(rows(db, "analysis_reference") == 0);
  const auto text = test::run_cli({"enhance", db.string(), "--regenerate", "--timings", "--quiet"}, dir.path / "fill");
  REQUIRE_MESSAGE(text.code == 0, text.err);
  CHECK(text.out.find("analysis cache: DOFs of 0 clips reused, " + std::to_string(n) + " computed") != std::string::npos);
  CHECK(generated(db) == before);
  const auto none = test::run_cli({"enhance", db.string(), "--regenerate", "--no-cache", "--timings", "--quiet"},
                                  dir.path / "nocache");
  REQUIRE_MESSAGE(none.code == 0, none.err);
  CHECK(none.out.find("analysis cache: DOFs of 0 clips reused, 0 computed") != std::string::npos);
  CHECK(generated(db) == before);
  // A missing corpus is an error naming it, exit 1.
  const auto missing = test::run_cli({"cache", (dir.path / "missing.db").string()}, dir.path / "missing");
  CHECK(missing.code == 1);
  CHECK(missing.err.find("missing.db") != std::string::npos);
}

TEST_CASE("analysis cache: `stylefill import` of BVH files stores the reference sums of the clips as parsed, with the bits of summing them from the corpus") {
  test::TempDir dir("cache-cli-import");
  const fs::path db = test::synth_corpus(dir.path);  // `stylefill synth`, then `stylefill import`
  CHECK(test::sql_count(db, "SELECT clips FROM analysis_reference") == members(db));
  CHECK(reference_bits(db, library::CacheMode::read) == reference_bits(db, library::CacheMode::off));
  const fs::path off = dir.path / "off.db";
  fs::copy_file(db, off);
  test::exec_sql(off, "DELETE FROM analysis_reference");
  const auto first = fill(db);
  CHECK(first.cache.reference_clips_read == 0);
  CHECK(first.cache.reference_clips_reused == members(db));
  fill(off, {.cache = false});
  CHECK(generated(db) == generated(off));
  CHECK(!generated(db).empty());
  // A second import, of one more clip: the sums grow by it, still those of summing all.
  const test::CliRun more = test::run_cli(test::synth_import_args(db, test::extra_clip(dir.path)), dir.path / "more");
  REQUIRE_MESSAGE(more.code == 0, more.err);
  CHECK(test::sql_count(db, "SELECT clips FROM analysis_reference") == members(db));  // a styled clip: the sums stay
  CHECK(reference_bits(db, library::CacheMode::read) == reference_bits(db, library::CacheMode::off));
}

TEST_CASE("analysis cache (Bandai): `stylefill import` stores the reference sums, and the first fill reads no clip for them and writes the bytes of one without the cache") {
  test::TempDir dir("cache-bandai-import");
  const auto data = test::bandai_dir();
  if (!data) return;
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  const test::CliRun imp = test::run_cli({"import", a.string(), data->string(), "--name-template",
                                          "dataset-1_{action}_{style}_{take}.bvh", "--neutral", "normal"},
                                         dir.path / "import");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  CHECK(members(a) == 20);
  CHECK(test::sql_count(a, "SELECT clips FROM analysis_reference") == 20);
  REQUIRE(import_bandai(b));
  const auto first = fill(a);
  CHECK(first.cache.reference_clips_read == 0);
  CHECK(first.cache.reference_clips_reused == 20);
  fill(b, {.cache = false});
  CHECK(generated(a) == generated(b));
  CHECK(generated(a).size() == 126);
}

TEST_CASE("analysis cache (Bandai): with and without the cache, cold and warm, the fill writes the same bytes") {
  test::TempDir dir("cache-bandai");
  const fs::path a = dir.path / "a.db", b = dir.path / "b.db";
  if (!import_bandai(a)) return;  // bandai_dir() reported the skip (or failed under STYLEFILL_REQUIRE_DATA=1)
  fs::copy_file(a, b);
  const auto cold = fill(a);
  CHECK(cold.cache.dofs_computed == 174);
  CHECK(cold.cache.reference_clips_read == 20);
  fill(b, {.cache = false});
  CHECK(generated(a) == generated(b));
  CHECK(generated(a).size() == 126);
  const auto second = fill(a, {.regenerate = true});
  CHECK(second.cache.dofs_staged == 174);
  CHECK(generated(a) == generated(b));
  const auto warm = fill(a, {.regenerate = true, .threads = 1});
  CHECK(warm.cache.dofs_hits == 174);
  CHECK(warm.cache.reference_clips_read == 0);
  CHECK(generated(a) == generated(b));
}

}  // namespace cache_test
