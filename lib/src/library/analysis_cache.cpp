#include "stylefill/library/analysis_cache.hpp"

#include <gnu/libc-version.h>

#include <Eigen/Core>
#include <bit>
#include <cmath>
#include <cstring>
#include <utility>

#include "stylefill/base/dmath.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/generated/source_state.hpp"
#include "stylefill/generated/version.hpp"

namespace stylefill::library {

namespace {

constexpr std::string_view kMotionMagic = "sfdofs1\n";
constexpr std::string_view kStateMagic = "sfrref1\n";

// Little-endian 64-bit fields, appended.
class Writer {
 public:
  void raw(std::string_view s) { out_.insert(out_.end(), s.begin(), s.end()); }
  void u64(std::uint64_t v) {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    out_.insert(out_.end(), b, b + 8);
  }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void doubles(std::span<const double> v) {
    i64(static_cast<std::int64_t>(v.size()));
    const std::size_t at = out_.size();
    out_.resize(at + 8 * v.size());
    if constexpr (std::endian::native == std::endian::little) {
      if (!v.empty()) std::memcpy(out_.data() + at, v.data(), 8 * v.size());  // the bytes are the format
    } else {
      for (std::size_t k = 0; k < v.size(); ++k) {
        const auto u = std::bit_cast<std::uint64_t>(v[k]);
        for (int i = 0; i < 8; ++i) out_[at + 8 * k + i] = static_cast<unsigned char>(u >> (8 * i));
      }
    }
  }
  void reserve(std::size_t n) { out_.reserve(n); }
  std::vector<unsigned char> take() { return std::move(out_); }

 private:
  std::vector<unsigned char> out_;
};

// The same fields read back; any read past the end, or a count that cannot fit in
// what is left, fails the whole decode (ok() false).
class Reader {
 public:
  explicit Reader(std::span<const unsigned char> b) : b_(b) {}
  bool ok() const { return ok_; }
  bool at_end() const { return p_ == b_.size(); }
  bool magic(std::string_view m) {
    if (!need(m.size()) || std::memcmp(b_.data() + p_, m.data(), m.size()) != 0) return ok_ = false;
    p_ += m.size();
    return true;
  }
  std::uint64_t u64() {
    if (!need(8)) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b_[p_ + i]) << (8 * i);
    p_ += 8;
    return v;
  }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() { return std::bit_cast<double>(u64()); }
  // A count of 8-byte items that follow: within [0, left / 8].
  std::size_t count() {
    const std::int64_t n = i64();
    if (!ok_ || n < 0 || static_cast<std::uint64_t>(n) > (b_.size() - p_) / 8) {
      ok_ = false;
      return 0;
    }
    return static_cast<std::size_t>(n);
  }
  std::vector<double> doubles() {
    std::vector<double> v(count());
    if constexpr (std::endian::native == std::endian::little) {
      if (!v.empty()) std::memcpy(v.data(), b_.data() + p_, 8 * v.size());  // count() checked the size
      p_ += 8 * v.size();
    } else {
      for (double& d : v) d = f64();
    }
    return v;
  }

 private:
  bool need(std::size_t n) {
    if (!ok_ || b_.size() - p_ < n) ok_ = false;
    return ok_;
  }
  std::span<const unsigned char> b_;
  std::size_t p_ = 0;
  bool ok_ = true;
};

// What built this binary, as far as it can change an analysis's bits: the version, the
// source state (a dirty tree's differences included), the compiler and the target.
std::string tool_stamp() {
  std::string s = std::string(kToolName) + " " + kVersion + " (" + kSourceState + ")";
#if defined(__VERSION__)
  s += " compiler " __VERSION__;
#endif
#if defined(__x86_64__)
  s += " x86_64";
#elif defined(__aarch64__)
  s += " aarch64";
#else
  s += " other-arch";
#endif
#if defined(__OPTIMIZE__)
  s += " optimized";
#endif
#if defined(__FAST_MATH__)
  s += " fast-math";
#endif
  // The instruction sets a build may use change how Eigen groups its sums and whether
  // multiply-adds fuse (the build uses neither: README, Determinism); the math library's
  // version changes atan2 and acos.
#if defined(__SSE4_2__)
  s += " sse4.2";
#endif
#if defined(__AVX__)
  s += " avx";
#endif
#if defined(__AVX2__)
  s += " avx2";
#endif
#if defined(__FMA__)
  s += " fma";
#endif
#if defined(__AVX512F__)
  s += " avx512f";
#endif
#if defined(__ARM_FEATURE_FMA)
  s += " arm-fma";
#endif
  s += " eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
       std::to_string(EIGEN_MINOR_VERSION);
  s += std::string(" libc ") + gnu_get_libc_version() + " " + dmath::implementation();
  return s + "\n";
}

Error damaged(const std::string& what) { return make_error(ErrorCode::database, "analysis cache: " + what); }

}  // namespace

std::vector<unsigned char> encode_motion(const motion::Motion& m) {
  Writer w;
  w.reserve(8 * (m.values.size() + m.fixed_values.size() + m.path_a.size() + m.path_b.size() + m.heading.size() +
                 m.raw_first_frame.size() + 3 * m.dofs.size() + 2 * m.fixed_channels.size() + 32));
  w.raw(kMotionMagic);
  w.f64(m.frame_time);
  w.i64(m.frame_count);
  w.i64(m.settings.up_axis);
  w.f64(m.settings.constant_epsilon);
  w.i64(static_cast<int>(m.settings.rotations));
  w.i64(m.dof_count());
  for (const motion::DofInfo& d : m.dofs) {
    w.i64(static_cast<int>(d.kind));
    w.i64(d.joint);
    w.i64(d.channel);
  }
  w.doubles(m.values);
  w.i64(m.root_joint);
  w.i64((m.root_has_rotation ? 1 : 0) | (m.root_has_translation ? 2 : 0));
  w.doubles(m.path_a);
  w.doubles(m.path_b);
  w.doubles(m.heading);
  w.i64(static_cast<std::int64_t>(m.fixed_channels.size()));
  for (int c : m.fixed_channels) w.i64(c);
  for (std::size_t b : m.fixed_begin) w.i64(static_cast<std::int64_t>(b));
  w.doubles(m.fixed_values);
  w.doubles(m.raw_first_frame);
  return w.take();
}

Result<motion::Motion> decode_motion(std::span<const unsigned char> bytes, const MotionHeader& expected) {
  Reader r(bytes);
  if (!r.magic(kMotionMagic)) return damaged("not a DOF payload of this format");
  motion::Motion m;
  m.skeleton = expected.skeleton;
  m.frame_time = r.f64();
  const std::int64_t frames = r.i64();
  m.settings.up_axis = static_cast<int>(r.i64());
  m.settings.constant_epsilon = r.f64();
  const std::int64_t rotations = r.i64();
  if (!r.ok() || frames != expected.frame_count || std::bit_cast<std::uint64_t>(m.frame_time) !=
                                                       std::bit_cast<std::uint64_t>(expected.frame_time))
    return damaged("the DOF payload is not of this clip (frame count or time differs)");
  if (m.settings.up_axis != expected.settings.up_axis ||
      std::bit_cast<std::uint64_t>(m.settings.constant_epsilon) !=
          std::bit_cast<std::uint64_t>(expected.settings.constant_epsilon) ||
      rotations != static_cast<int>(expected.settings.rotations))
    return damaged("the DOF payload was made with other motion settings");
  m.frame_count = expected.frame_count;
  m.settings = expected.settings;
  const std::size_t dofs = r.count();
  m.dofs.resize(dofs);
  for (motion::DofInfo& d : m.dofs) {
    const std::int64_t kind = r.i64(), joint = r.i64(), channel = r.i64();
    if (kind < 0 || kind > static_cast<int>(motion::DofKind::root_tilt) || joint < -1 || joint > 1 << 20 ||
        channel < -1 || channel > 1 << 20)
      return damaged("a DOF of the payload is out of range");
    d = {static_cast<motion::DofKind>(kind), static_cast<int>(joint), static_cast<int>(channel)};
  }
  m.values = r.doubles();
  const std::int64_t root = r.i64();
  if (root < -1 || root > 1 << 20) return damaged("the payload's motion root is out of range");
  m.root_joint = static_cast<int>(root);
  const std::int64_t flags = r.i64();
  m.root_has_rotation = flags & 1;
  m.root_has_translation = flags & 2;
  m.path_a = r.doubles();
  m.path_b = r.doubles();
  m.heading = r.doubles();
  const std::size_t fixed = r.count();
  m.fixed_channels.resize(fixed);
  for (int& c : m.fixed_channels) {
    const std::int64_t v = r.i64();
    if (v < 0 || v > 1 << 20) return damaged("a fixed channel of the payload is out of range");
    c = static_cast<int>(v);
  }
  m.fixed_begin.resize(fixed + 1);
  for (std::size_t& b : m.fixed_begin) b = static_cast<std::size_t>(r.i64());
  m.fixed_values = r.doubles();
  m.raw_first_frame = r.doubles();
  if (!r.ok() || !r.at_end() || (flags & ~std::int64_t{3}) != 0) return damaged("DOF payload sizes do not agree");
  // The reference goes where decompose puts it: on a Motion with log-map DOFs only.
  for (const motion::DofInfo& d : m.dofs)
    if (d.kind == motion::DofKind::rotation_log) m.reference = expected.reference;
  // Everything compose and the transfer index by must agree with the skeleton.
  if (Status st = motion::validate(m); !st.ok()) return damaged(st.error().message);
  return m;
}

std::vector<unsigned char> encode_reference_state(const motion::RotationReferenceBuilder::State& s) {
  Writer w;
  w.raw(kStateMagic);
  w.i64(s.joints);
  for (int j = 0; j < std::max(0, s.joints); ++j) {
    for (int k = 0; k < 4; ++k) w.f64(s.sum[j][k]);
    for (int k = 0; k < 4; ++k) w.f64(s.first[j][k]);
    w.i64(s.have_first[j]);
  }
  return w.take();
}

Result<motion::RotationReferenceBuilder::State> decode_reference_state(std::span<const unsigned char> bytes) {
  Reader r(bytes);
  if (!r.magic(kStateMagic)) return damaged("not a reference payload of this format");
  motion::RotationReferenceBuilder::State s;
  const std::int64_t joints = r.i64();
  if (!r.ok() || joints < -1 || joints > 1 << 20) return damaged("bad reference payload header");
  s.joints = static_cast<int>(joints);
  const auto J = static_cast<std::size_t>(std::max(0, s.joints));
  if (J * 9 * 8 != bytes.size() - kStateMagic.size() - 8) return damaged("reference payload sizes do not agree");
  s.sum.resize(J);
  s.first.resize(J);
  s.have_first.resize(J);
  for (std::size_t j = 0; j < J && r.ok(); ++j) {
    for (int k = 0; k < 4; ++k) s.sum[j][k] = r.f64();
    for (int k = 0; k < 4; ++k) s.first[j][k] = r.f64();
    const std::int64_t have = r.i64();
    if (have != 0 && have != 1) return damaged("bad reference payload flag");
    s.have_first[j] = static_cast<char>(have);
  }
  if (!r.ok() || !r.at_end()) return damaged("reference payload sizes do not agree");
  for (std::size_t j = 0; j < J; ++j)
    if (!s.sum[j].allFinite() || !s.first[j].allFinite()) return damaged("a reference sum is not finite");
  return s;
}

std::string dofs_key_prefix(const motion::MotionSettings& settings, const motion::RotationReference* reference) {
  Sha256 h;
  h.update("stylefill-dofs-key-v1\n" + tool_stamp());
  h.update("up " + std::to_string(settings.up_axis) + " rotations " +
           std::to_string(static_cast<int>(settings.rotations)) + " epsilon ");
  hash_double(h, settings.constant_epsilon);
  h.update("\nreference ");
  if (reference) {
    h.update(std::to_string(reference->joint.size()) + "\n");
    for (const Eigen::Quaterniond& q : reference->joint)
      for (int k = 0; k < 4; ++k) hash_double(h, q.coeffs()[k]);
  } else {
    h.update("none\n");
  }
  return h.hex();
}

std::string dofs_key(std::string_view clip_hash, std::string_view prefix) {
  Sha256 h;
  h.update(prefix);
  h.update(" ");
  h.update(clip_hash);
  return h.hex();
}

std::string reference_key(bool from_import) {
  return sha256_hex(std::string(from_import ? "stylefill-reference-key-v1 import\n" : "stylefill-reference-key-v1\n") +
                    tool_stamp());
}

std::string reference_digest(std::span<const std::pair<std::int64_t, std::string>> id_hash) {
  Sha256 h;
  h.update("stylefill-reference-clips-v2\n");
  for (const auto& [id, hash] : id_hash) h.update(std::to_string(id) + " " + hash + "\n");
  return h.hex();
}

AnalysisCache::AnalysisCache(const corpus::Corpus& corpus, CacheMode mode)
    : corpus_(&corpus), mode_(corpus.has_analysis_cache() ? mode : CacheMode::off) {
  if (mode_ == CacheMode::read_write && corpus.mode() == corpus::OpenMode::read_only) mode_ = CacheMode::read;
}

Result<std::optional<CacheRow>> AnalysisCache::find_dofs(std::int64_t id, const std::string& key) {
  std::optional<CacheRow> out;
  if (mode_ == CacheMode::off) return out;
  if (!find_dofs_) {
    SF_ASSIGN(corpus::sql::Statement prepared,
              corpus_->database().prepare("SELECT key, checksum, payload FROM analysis_cache "
                                          "WHERE clip_id = ?1 AND kind = 'dofs'"));
    find_dofs_.emplace(std::move(prepared));
  }
  corpus::sql::Statement& st = *find_dofs_;
  // Reset on the way out, so no read stays open on the connection between calls (the
  // fill's writer thread commits on it).
  struct ResetOnExit {
    corpus::sql::Statement& s;
    ~ResetOnExit() { s.reset(); }
  } reset_on_exit{st};
  SF_TRY(st.bind_all(id));
  SF_ASSIGN(const bool row, st.step());
  if (!row || st.column_text(0) != key) {
    ++counts_.dofs_computed;
    if (row) ++counts_.dofs_stale;
    return out;
  }
  CacheRow r;
  r.clip_id = id;
  r.key = key;
  r.checksum = st.column_text(1);
  const auto blob = st.column_blob(2);
  r.payload.assign(blob.begin(), blob.end());
  out = std::move(r);
  return out;
}

Result<std::optional<CachedReference>> AnalysisCache::find_reference(const std::string& topology) {
  std::optional<CachedReference> out;
  if (mode_ == CacheMode::off) return out;
  SF_ASSIGN(corpus::sql::Statement st,
            corpus_->database().prepare("SELECT key, last_id, clips, digest, checksum, state FROM analysis_reference "
                                        "WHERE topology = ?1"));
  SF_TRY(st.bind_all(topology));
  SF_ASSIGN(const bool row, st.step());
  if (!row) return out;
  const std::string key = st.column_text(0);
  if (key != reference_key(false) && key != reference_key(true)) return out;
  const auto blob = st.column_blob(5);
  if (checksum(blob) != st.column_text(4)) return out;
  auto state = decode_reference_state(blob);
  if (!state.ok()) return out;
  out = CachedReference{st.column_int(1), st.column_int(2), st.column_text(3), std::move(state).value(),
                        key == reference_key(true)};
  return out;
}

bool AnalysisCache::verify(const CacheRow& row) { return checksum(row.payload) == row.checksum; }

std::string AnalysisCache::checksum(std::span<const unsigned char> payload) {
  Sha256 h;
  h.update(payload);
  return h.hex();
}

void AnalysisCache::stage_dofs(std::int64_t id, std::string key, std::vector<unsigned char> payload,
                               std::string checksum) {
  if (!writes()) return;
  CacheRow r;
  r.clip_id = id;
  r.key = std::move(key);
  r.checksum = std::move(checksum);
  r.payload = std::move(payload);
  staged_.push_back(std::move(r));
  ++counts_.dofs_staged;
}

void AnalysisCache::stage_reference(const std::string& topology, const CachedReference& ref) {
  if (!writes()) return;
  CacheRow r;
  r.topology = topology;
  r.last_id = ref.last_id;
  r.clips = ref.clips;
  r.digest = ref.digest;
  r.key = reference_key(ref.from_import);
  r.payload = encode_reference_state(ref.state);
  r.checksum = checksum(r.payload);
  staged_.push_back(std::move(r));
}

Status write_cache_rows(corpus::Corpus& corpus, std::span<const CacheRow> rows) {
  if (rows.empty()) return {};
  corpus::sql::Database& db = corpus.database();
  SF_ASSIGN(corpus::sql::Transaction tx, corpus::sql::Transaction::begin(db));
  SF_ASSIGN(corpus::sql::Statement dofs,
            db.prepare("INSERT OR REPLACE INTO analysis_cache (clip_id, kind, key, payload, checksum) "
                       "VALUES (?1, 'dofs', ?2, ?3, ?4)"));
  SF_ASSIGN(corpus::sql::Statement ref,
            db.prepare("INSERT OR REPLACE INTO analysis_reference (topology, key, last_id, clips, digest, state, "
                       "checksum) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"));
  for (const CacheRow& r : rows) {
    corpus::sql::Statement& st = r.topology.empty() ? dofs : ref;
    st.reset();
    if (r.topology.empty())
      SF_TRY(st.bind_all(r.clip_id, r.key, std::span<const unsigned char>(r.payload), r.checksum));
    else
      SF_TRY(st.bind_all(r.topology, r.key, r.last_id, r.clips, r.digest, std::span<const unsigned char>(r.payload),
                         r.checksum));
    SF_TRY(st.run());
  }
  return tx.commit();
}

Result<CacheStats> cache_stats(const corpus::Corpus& corpus) {
  CacheStats s;
  SF_ASSIGN(corpus::sql::Statement clips,
            corpus.database().prepare("SELECT count(*) FROM clips WHERE origin = 'captured'"));
  SF_TRY(clips.step_row());
  s.captured_clips = clips.column_int(0);
  if (!corpus.has_analysis_cache()) return s;
  SF_ASSIGN(corpus::sql::Statement st,
            corpus.database().prepare("SELECT (SELECT count(*) FROM analysis_cache), "
                                      "(SELECT coalesce(sum(length(payload)), 0) FROM analysis_cache), "
                                      "(SELECT count(*) FROM analysis_reference), "
                                      "(SELECT coalesce(sum(length(state)), 0) FROM analysis_reference)"));
  SF_TRY(st.step_row());
  s.dofs_rows = st.column_int(0);
  s.dofs_bytes = st.column_int(1);
  s.reference_rows = st.column_int(2);
  s.reference_bytes = st.column_int(3);
  return s;
}

Status clear_cache(corpus::Corpus& corpus) {
  if (!corpus.has_analysis_cache()) return {};
  SF_ASSIGN(corpus::sql::Transaction tx, corpus::sql::Transaction::begin(corpus.database()));
  SF_TRY(corpus.database().exec("DELETE FROM analysis_cache; DELETE FROM analysis_reference;"));
  return tx.commit();
}

}  // namespace stylefill::library
