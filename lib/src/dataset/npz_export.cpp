#include "stylefill/dataset/npz_export.hpp"

#include <sys/stat.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "stylefill/dataset/clip_arrays.hpp"
#include "split.hpp"
#include "stylefill/base/npz.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/corpus/sqlite.hpp"
#include "stylefill/enhance/provenance.hpp"

namespace stylefill::dataset {

namespace {

using ojson = nlohmann::ordered_json;

std::string where_of(const corpus::Corpus& c, const corpus::ClipRecord& r) {
  return c.path() + " clip " + std::to_string(r.id) + " (" + r.name + ")";
}

static_assert(std::endian::native == std::endian::little, "the .npy arrays are declared little-endian ('<')");

template <class T>
std::string raw_bytes(const std::vector<T>& v) {
  std::string s(v.size() * sizeof(T), '\0');
  if (!v.empty()) std::memcpy(s.data(), v.data(), s.size());
  return s;
}

std::string bool_bytes(const std::vector<char>& v) {
  std::string s(v.begin(), v.end());
  for (char& c : s) c = c ? 1 : 0;
  return s;
}

// What the export reads before its first array: clips, their skeleton, provenance.
struct Plan {
  std::vector<corpus::ClipRecord> clips;
  std::string neutral;
  motion::SkeletonPtr skeleton;             // the first of `skeletons`: names, parents, channels
  std::vector<motion::SkeletonPtr> skeletons;  // every stored skeleton, in order of first use
  std::vector<std::int64_t> clip_skeleton;     // per clip, its index into `skeletons`
  int root_joint = 0;
  std::vector<transfer::Leg> legs;
  ClipInputs inputs;
  ojson manifest_clips = ojson::array();
  std::vector<std::int64_t> start;  // first frame of each clip; start.back() = total
  std::vector<FoldIndex> folds;
};

// Whether two skeletons are one rig: joint names, parents, channels and End Sites
// agree (OFFSETs may differ: each stored skeleton keeps its own).
bool same_rig(const motion::Skeleton& a, const motion::Skeleton& b) {
  if (a.joint_count() != b.joint_count()) return false;
  for (int j = 0; j < a.joint_count(); ++j) {
    const motion::JointDesc &x = a.joint(j), &y = b.joint(j);
    if (x.name != y.name || x.parent != y.parent || x.channels != y.channels ||
        x.end_site.has_value() != y.end_site.has_value())
      return false;
  }
  return true;
}

// The stored skeletons of `p.clips`, in order of first use, all of one rig.
Status load_skeletons(const corpus::Corpus& corpus, Plan& p) {
  std::map<std::int64_t, std::int64_t> index;
  for (const auto& r : p.clips) {
    auto [it, fresh] = index.try_emplace(r.skeleton_id, static_cast<std::int64_t>(p.skeletons.size()));
    if (fresh) {
      SF_ASSIGN(motion::SkeletonPtr sk, corpus.load_skeleton(r.skeleton_id));
      if (!p.skeletons.empty() && !same_rig(*p.skeletons.front(), *sk))
        return make_error(ErrorCode::validation,
                          "the npz export holds one rig (joint names, parents and channels), and the corpus has two: " +
                              where_of(corpus, p.clips.front()) + " and " + where_of(corpus, r) + " differ",
                          corpus.path());
      p.skeletons.push_back(std::move(sk));
    }
    p.clip_skeleton.push_back(it->second);
  }
  return {};
}

Result<Plan> make_plan(const corpus::Corpus& corpus, const NpzOptions& o) {
  Plan p;
  SF_ASSIGN(p.clips, corpus.list_clips());
  if (p.clips.empty()) return make_error(ErrorCode::not_found, "the corpus has no clips to export", corpus.path());
  SF_TRY(load_skeletons(corpus, p));
  SF_ASSIGN(const std::optional<std::string> neutral, corpus.neutral_style());
  p.neutral = neutral.value_or(std::string(corpus::kDefaultNeutralStyle));
  p.skeleton = p.skeletons.front();
  p.root_joint = root_joint_of(*p.skeleton);
  SF_ASSIGN(p.legs, transfer::find_legs(*p.skeleton, o.feet));
  std::map<std::pair<std::string, std::string>, std::vector<std::int64_t>> by_cell;  // (action, style) -> clips
  for (const auto& r : p.clips)
    if (r.origin == corpus::Origin::captured) by_cell[{r.action, r.style}].push_back(r.id);
  p.start.push_back(0);
  for (const auto& r : p.clips) {
    p.start.push_back(p.start.back() + r.frame_count);
    SF_ASSIGN(const std::optional<nlohmann::json> prov, corpus.provenance(r.id));
    std::optional<std::vector<std::int64_t>> read = std::vector<std::int64_t>{};
    if (r.origin == corpus::Origin::generated) read.reset();
    if (r.origin == corpus::Origin::generated && prov) {
      SF_ASSIGN(const enhance::ProvenanceLinks links, enhance::read_provenance_links(*prov, where_of(corpus, r)));
      read = std::vector<std::int64_t>{links.derived_from};
      for (const auto& u : links.used) read->push_back(u.id);
      // `used` lists only the largest shares: every clip of the groups it drew on counts as read.
      if (!links.complete())
        for (const auto& g : links.groups)
          if (const auto it = by_cell.find({g.action, g.style}); it != by_cell.end())
            read->insert(read->end(), it->second.begin(), it->second.end());
    }
    p.inputs.push_back(std::move(read));
    p.manifest_clips.push_back(corpus::manifest_entry(r, "", prov));
  }
  SF_ASSIGN(p.folds, make_fold_indices(o.split, p.clips, p.inputs, p.neutral));
  return p;
}

ojson manifest_of(const corpus::Corpus& corpus, const Plan& p, const NpzOptions& o) {
  ojson m = corpus::manifest_head("stylefill-npz", corpus.path());
  m["corpus_digest"] = corpus::corpus_digest(p.clips);
  m["neutral_style"] = p.neutral;
  m["rotations"] = "local (parent-relative) unit quaternions (w, x, y, z); w >= 0 on a clip's first frame, then "
                   "each frame in the hemisphere of the one before";
  m["root_joint"] = p.skeleton->joint(p.root_joint).name;
  ojson c;
  c["rule"] = "stylefill's foot-contact rule (the foot cleanup's), applied to each clip as stored";
  c["feet"] = ojson::array();
  for (const auto& l : p.legs) c["feet"].push_back(p.skeleton->joint(l.foot).name);
  c["up_axis"] = o.feet.up_axis;
  c["height_threshold"] = o.feet.height_threshold;
  c["speed_threshold"] = o.feet.speed_threshold;
  c["min_contact_frames"] = o.feet.min_contact_frames;
  m["contacts"] = c;
  m["statistics"] = "over captured clips only (and, per fold, its train clips): population mean and std of each "
                    "quaternion component and of the root velocity (units per second)";
  ojson folds = ojson::array();
  for (const FoldIndex& f : p.folds) {
    ojson fj;
    fj["name"] = f.name;
    fj["partition"] = f.partition;
    fj["actions"] = f.actions;
    fj["hidden_cells"] = ojson::array();
    for (const auto& [a, s] : f.cells) fj["hidden_cells"].push_back(a + ":" + s);
    fj["test"] = f.test.size();
    fj["train"] = f.train.size();
    fj["generated_left_out"] = f.leaking;
    folds.push_back(std::move(fj));
  }
  m["split"] = o.split.kind == SplitSpec::Kind::none ? ojson(nullptr) : ojson(std::move(folds));
  m["clip_count"] = p.clips.size();
  m["clips"] = p.manifest_clips;
  return m;
}

// Handles of the arrays written clip by clip, and of the statistics written last.
struct Streams {
  int rotations = -1, translations = -1, root = -1, contacts = -1;
  std::vector<std::vector<int>> stats;  // [0]: all captured clips, then one per fold: 4 each
};

Status declare_text(NpzWriter& w, const std::string& name, const std::vector<std::string>& values) {
  SF_ASSIGN(auto text, npy_text_array(values, name));
  SF_TRY(w.declare(name, text.first, {static_cast<std::int64_t>(values.size())}, std::move(text.second)));
  return {};
}

Status declare_skeleton(NpzWriter& w, const Plan& p) {
  const motion::Skeleton& sk = *p.skeleton;
  const std::int64_t J = sk.joint_count(), S = static_cast<std::int64_t>(p.skeletons.size());
  std::vector<std::string> names;
  std::vector<std::int64_t> parents;
  std::vector<char> has_end;
  for (int j = 0; j < J; ++j) {
    names.push_back(sk.joint(j).name);
    parents.push_back(sk.parent(j));
    has_end.push_back(sk.joint(j).end_site ? 1 : 0);
  }
  std::vector<double> offsets, ends;
  for (const motion::SkeletonPtr& s : p.skeletons)
    for (int j = 0; j < J; ++j)
      for (int k = 0; k < 3; ++k) {
        offsets.push_back(s->joint(j).offset[k]);
        ends.push_back(s->joint(j).end_site ? (*s->joint(j).end_site)[k] : 0.0);
      }
  SF_TRY(declare_text(w, "joint_names", names));
  SF_TRY(w.declare("joint_parents", npy_i8(), {J}, raw_bytes(parents)));
  SF_TRY(w.declare("has_end_site", npy_bool(), {J}, bool_bytes(has_end)));
  SF_TRY(w.declare("skeleton_offsets", npy_f8(), {S, J, 3}, raw_bytes(offsets)));
  SF_TRY(w.declare("skeleton_end_sites", npy_f8(), {S, J, 3}, raw_bytes(ends)));
  SF_TRY(w.declare("clip_skeleton", npy_i8(), {static_cast<std::int64_t>(p.clips.size())}, raw_bytes(p.clip_skeleton)));
  SF_TRY(w.declare("root_joint", npy_i8(), {}, raw_bytes(std::vector<std::int64_t>{p.root_joint})));
  std::vector<std::int64_t> feet;
  for (const auto& l : p.legs) feet.push_back(l.foot);
  SF_TRY(w.declare("foot_joints", npy_i8(), {static_cast<std::int64_t>(feet.size())}, raw_bytes(feet)));
  return {};
}

Status declare_index(NpzWriter& w, const Plan& p) {
  std::vector<std::string> name, action, style, take, origin, hash;
  std::vector<std::int64_t> id, frames;
  std::vector<double> frame_time;
  for (const auto& r : p.clips) {
    name.push_back(r.name);
    action.push_back(r.action);
    style.push_back(r.style);
    take.push_back(r.take);
    origin.push_back(std::string(corpus::origin_name(r.origin)));
    hash.push_back(r.hash);
    id.push_back(r.id);
    frames.push_back(r.frame_count);
    frame_time.push_back(r.frame_time);
  }
  const std::int64_t N = static_cast<std::int64_t>(p.clips.size());
  std::vector<std::int64_t> start(p.start.begin(), p.start.end() - 1);
  SF_TRY(w.declare("clip_start", npy_i8(), {N}, raw_bytes(start)));
  SF_TRY(w.declare("clip_frames", npy_i8(), {N}, raw_bytes(frames)));
  SF_TRY(w.declare("clip_id", npy_i8(), {N}, raw_bytes(id)));
  SF_TRY(w.declare("frame_time", npy_f8(), {N}, raw_bytes(frame_time)));
  for (const auto& [key, values] : {std::pair{"clip_name", &name}, std::pair{"clip_action", &action},
                                    std::pair{"clip_style", &style}, std::pair{"clip_take", &take},
                                    std::pair{"clip_origin", &origin}, std::pair{"clip_content_hash", &hash}})
    SF_TRY(declare_text(w, key, *values));
  return {};
}

Result<Streams> declare_arrays(NpzWriter& w, const corpus::Corpus& corpus, const Plan& p, const NpzOptions& o) {
  const std::string manifest = manifest_of(corpus, p, o).dump(-1, ' ', false, ojson::error_handler_t::replace);
  SF_TRY(w.declare("manifest", npy_bytes(manifest.size()), {}, manifest));
  SF_TRY(declare_skeleton(w, p));
  SF_TRY(declare_index(w, p));
  const std::int64_t F = p.start.back(), J = p.skeleton->joint_count(), L = static_cast<std::int64_t>(p.legs.size());
  Streams s;
  SF_ASSIGN(s.rotations, w.declare("rotations", npy_f8(), {F, J, 4}));
  SF_ASSIGN(s.translations, w.declare("translations", npy_f8(), {F, J, 3}));
  SF_ASSIGN(s.root, w.declare("root_position", npy_f8(), {F, 3}));
  SF_ASSIGN(s.contacts, w.declare("contacts", npy_bool(), {F, L}));
  auto declare_stats = [&](const std::string& prefix) -> Status {
    std::vector<int> h;
    for (const char* key : {"rotations_mean", "rotations_std"}) {
      SF_ASSIGN(const int a, w.declare(prefix + key, npy_f8(), {J, 4}));
      h.push_back(a);
    }
    for (const char* key : {"root_velocity_mean", "root_velocity_std"}) {
      SF_ASSIGN(const int a, w.declare(prefix + key, npy_f8(), {3}));
      h.push_back(a);
    }
    s.stats.push_back(std::move(h));
    return {};
  };
  SF_TRY(declare_stats(""));
  for (const FoldIndex& f : p.folds) {
    const std::string prefix = "split/" + f.name + "/";
    SF_TRY(w.declare(prefix + "train", npy_i8(), {static_cast<std::int64_t>(f.train.size())}, raw_bytes(f.train)));
    SF_TRY(w.declare(prefix + "test", npy_i8(), {static_cast<std::int64_t>(f.test.size())}, raw_bytes(f.test)));
    SF_TRY(declare_stats(prefix));
  }
  return s;
}

// Writes every clip's frames; returns each clip's rotation and root-velocity moments.
Result<std::vector<std::pair<Moments, Moments>>> write_clips(NpzWriter& w, const corpus::Corpus& corpus, const Plan& p,
                                                             const Streams& s, const NpzOptions& o) {
  const int J = p.skeleton->joint_count();
  const std::uint64_t L = p.legs.size();
  std::vector<std::pair<Moments, Moments>> moments;
  for (std::size_t i = 0; i < p.clips.size(); ++i) {
    if (o.cancel && o.cancel->load()) return make_error(ErrorCode::interrupted, "export interrupted", corpus.path());
    const corpus::ClipRecord& r = p.clips[i];
    SF_ASSIGN(const motion::Animation anim, corpus.load_animation(r.id));
    SF_ASSIGN(const ClipArrays a, clip_arrays(anim, p.root_joint, p.legs, o.feet, where_of(corpus, r)));
    const std::uint64_t f0 = static_cast<std::uint64_t>(p.start[i]);
    SF_TRY(w.write(s.rotations, f0 * J * 4 * 8, raw_bytes(a.rotations)));
    SF_TRY(w.write(s.translations, f0 * J * 3 * 8, raw_bytes(a.translations)));
    SF_TRY(w.write(s.root, f0 * 3 * 8, raw_bytes(a.root)));
    SF_TRY(w.write(s.contacts, f0 * L, bool_bytes(a.contacts)));
    moments.emplace_back(rotation_moments(a, J), root_velocity_moments(a, r.frame_time));
    if (o.progress) o.progress(static_cast<int>(i) + 1, static_cast<int>(p.clips.size()));
  }
  return moments;
}

// The statistics over the captured clips among `positions`, combined in export order.
Status write_stats(NpzWriter& w, const std::vector<int>& handles, const Plan& p,
                   const std::vector<std::pair<Moments, Moments>>& moments, const std::vector<std::int64_t>& positions) {
  Moments rot(static_cast<std::size_t>(p.skeleton->joint_count()) * 4), vel(3);
  for (const std::int64_t i : positions)
    if (p.clips[i].origin == corpus::Origin::captured) {
      rot.add(moments[i].first);
      vel.add(moments[i].second);
    }
  SF_TRY(w.write(handles[0], 0, raw_bytes(rot.mean)));
  SF_TRY(w.write(handles[1], 0, raw_bytes(rot.stddev())));
  SF_TRY(w.write(handles[2], 0, raw_bytes(vel.mean)));
  return w.write(handles[3], 0, raw_bytes(vel.stddev()));
}

// Whether the regular file at `path` is a stylefill npz: its first entry is manifest.npy
// holding {"format":"stylefill-npz", ...} (how export_npz writes every archive).
bool is_stylefill_npz(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const std::string_view entry = "manifest.npy";
  if (head.size() < 30 + entry.size() || head.compare(0, 4, "PK\x03\x04") != 0 || head.compare(30, entry.size(), entry) != 0)
    return false;
  return head.find("{\"format\":\"stylefill-npz\"") != std::string::npos;
}

// Whether FILE may be written: missing, or with force a stylefill npz (never a link,
// a folder, a device, the corpus or any other file). Returns whether it exists.
Result<bool> check_target(const std::string& path, bool force) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return false;
    return make_error(ErrorCode::io, std::string("cannot look at it: ") + std::strerror(errno), path);
  }
  if (S_ISLNK(st.st_mode)) return make_error(ErrorCode::io, "is a symbolic link; links are not followed", path);
  if (S_ISDIR(st.st_mode)) return make_error(ErrorCode::io, "is a folder; give the npz file's name", path);
  if (!S_ISREG(st.st_mode)) return make_error(ErrorCode::io, "exists and is not a regular file", path);
  if (!force) return make_error(ErrorCode::conflict, "file exists (force replaces an earlier stylefill npz)", path);
  if (!is_stylefill_npz(path))
    return make_error(ErrorCode::conflict,
                      "file exists and is not a stylefill npz export, so force will not replace it; remove it or "
                      "export to a new name",
                      path);
  return true;
}

}  // namespace

namespace {

Result<NpzReport> write_npz(const corpus::Corpus& corpus, const std::string& path, const NpzOptions& o, bool replace) {
  SF_ASSIGN(const corpus::sql::ReadTransaction snapshot, corpus::sql::ReadTransaction::begin(corpus.database()));
  SF_ASSIGN(const Plan p, make_plan(corpus, o));
  SF_ASSIGN(NpzWriter w, NpzWriter::create(path, NpzWriter::Options{o.zip64_limit, replace}));
  SF_ASSIGN(const Streams s, declare_arrays(w, corpus, p, o));
  SF_TRY(w.lay_out());
  SF_ASSIGN(const auto moments, write_clips(w, corpus, p, s, o));
  std::vector<std::int64_t> all(p.clips.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::int64_t>(i);
  SF_TRY(write_stats(w, s.stats[0], p, moments, all));
  for (std::size_t f = 0; f < p.folds.size(); ++f) SF_TRY(write_stats(w, s.stats[f + 1], p, moments, p.folds[f].train));
  if (o.cancel && o.cancel->load()) return make_error(ErrorCode::interrupted, "export interrupted", corpus.path());
  SF_TRY(w.commit());
  NpzReport rep;
  if (!w.warning().empty()) rep.warnings.push_back(w.warning());
  rep.clips = static_cast<int>(p.clips.size());
  for (const auto& r : p.clips) (r.origin == corpus::Origin::captured ? rep.captured : rep.generated)++;
  rep.frames = p.start.back();
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) rep.bytes = static_cast<std::uint64_t>(st.st_size);
  rep.digest = corpus::corpus_digest(p.clips);
  for (const FoldIndex& f : p.folds) rep.folds.push_back(f.name);
  return rep;
}

}  // namespace

Result<NpzReport> export_npz(const corpus::Corpus& corpus, const std::string& path, const NpzOptions& o) {
  SF_ASSIGN(const bool exists, check_target(path, o.force));
  auto rep = write_npz(corpus, path, o, exists);
  if (!rep.ok()) {
    Error e = rep.take_error();
    e.message += "; " + path + " was left as it was";
    return e;
  }
  return rep;
}

}  // namespace stylefill::dataset
