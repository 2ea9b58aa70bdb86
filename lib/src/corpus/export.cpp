#include "stylefill/corpus/export.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "stylefill/base/fs.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/bvh/portable.hpp"
#include "stylefill/bvh/writer.hpp"
#include "stylefill/corpus/sqlite.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/motion/builder.hpp"

namespace stylefill::corpus {

namespace fs = std::filesystem;

namespace {

Error io_error(const fs::path& p, const std::string& why) { return make_error(ErrorCode::io, why, p.string()); }

// The clip's labels must still pass the import rules: they become path components.
Status check_path_labels(const ClipRecord& r, const std::string& db) {
  const std::string where = db + " clip " + std::to_string(r.id);
  for (const auto& [kind, value] : {std::pair{"action", &r.action}, std::pair{"style", &r.style}}) {
    SF_ASSIGN(const std::string norm, normalize_label(*value, kind, where));
    if (norm != *value)
      return make_error(ErrorCode::database, std::string(kind) + " label '" + printable(*value) + "' is not lower-case",
                        where);
  }
  return validate_clip_name(r.name, where);
}

// Where the export lands: OUTDIR's parent (created when missing, followed as given,
// `..` included, as the kernel resolves it) and OUTDIR's own name in it, never a
// symbolic link. A non-empty OUTDIR is replaced only with force, and only when it is a
// finished stylefill export (its manifest.json says so): force must never delete a
// folder the user keeps other things in. What was found is recorded, so that the swap
// can tell whether OUTDIR changed while the export was written.
struct Target {
  Dir parent;
  std::string name;
  bool exists = false, empty = false;
  Dir::Identity identity;  // of OUTDIR when it exists
};

Result<Target> inspect_outdir(const std::string& outdir, bool force) {
  std::string text = outdir;
  while (text.size() > 1 && text.back() == '/') text.pop_back();
  const fs::path out(text);
  const std::string name = out.filename().string();
  if (name.empty() || name == "." || name == ".." || text == "/")
    return io_error(outdir, "give the export folder by name (not '.', '..' or '/')");
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::exists(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) return io_error(parent, "cannot create folder: " + ec.message());
  }
  SF_ASSIGN(Dir parent_dir, Dir::open(parent.string(), /*follow_last=*/true));
  SF_ASSIGN(const Dir::Kind kind, parent_dir.kind(name));
  if (kind == Dir::Kind::link) return io_error(outdir, "is a symbolic link; give the real folder to export into");
  if (kind != Dir::Kind::missing && kind != Dir::Kind::folder) return io_error(outdir, "exists and is not a folder");
  Target t{std::move(parent_dir), name, kind == Dir::Kind::folder, false, {}};
  if (!t.exists) return t;
  SF_ASSIGN(t.identity, t.parent.identity(name));
  SF_ASSIGN(const Dir::Identity here, t.parent.identity("."));
  if (here.device != t.identity.device)
    return io_error(outdir, "is a mount point (another filesystem than its parent's); the export is written beside "
                            "it and renamed into place, so export into a folder inside it");
  SF_ASSIGN(const Dir old, t.parent.subdir(name, /*create=*/false));
  SF_ASSIGN(const std::vector<std::string> names, old.list());
  t.empty = names.empty();
  if (t.empty) return t;
  if (!force) return make_error(ErrorCode::conflict, "folder is not empty (force replaces an earlier export)", outdir);
  bool is_export = false;
  if (auto text_m = old.read_file("manifest.json", std::size_t{1} << 30); text_m.ok()) {
    const nlohmann::json m = nlohmann::json::parse(*text_m, nullptr, /*allow_exceptions=*/false);
    is_export = m.is_object() && m.value("format", std::string()) == "stylefill-export";
  }
  if (!is_export)
    return make_error(ErrorCode::conflict,
                      "folder is not empty and is not a finished stylefill export (no stylefill manifest.json), so "
                      "force will not replace it; remove it or export into a new folder",
                      outdir);
  return t;
}

// Staging folders beside OUTDIR: ".NAME.stylefill-export-PID-RANDOM", each flocked by
// the export writing it for as long as it runs. One nobody holds is a killed export's,
// and is removed before a new export starts.
constexpr std::string_view kStagingTag = ".stylefill-export-";

std::string staging_prefix(const std::string& name) { return "." + name + std::string(kStagingTag); }

Status remove_stale_staging(const Dir& parent, const std::string& name) {
  SF_ASSIGN(const std::vector<std::string> names, parent.list());
  const std::string prefix = staging_prefix(name);
  for (const std::string& n : names) {
    if (n.rfind(prefix, 0) != 0) continue;
    auto dir = parent.subdir(n, /*create=*/false);
    if (!dir.ok()) continue;  // not a folder: not ours
    SF_ASSIGN(const bool free, dir->try_lock());
    if (free) SF_TRY(parent.remove_tree(n));
  }
  return {};
}

// A new, locked staging folder.
Result<std::pair<std::string, Dir>> make_staging(const Dir& parent, const std::string& name) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0; attempt < 100; ++attempt) {
    const unsigned long long salt =
        static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
        (static_cast<unsigned long long>(counter.fetch_add(1)) << 48);
    const std::string n = staging_prefix(name) + std::to_string(::getpid()) + "-" + sha256_hex(std::to_string(salt)).substr(0, 8);
    auto dir = parent.make_new_subdir(n);
    if (!dir.ok()) {
      if (dir.error().code == ErrorCode::conflict) continue;
      return dir.take_error();
    }
    SF_ASSIGN(const bool locked, dir->try_lock());
    if (!locked) return make_error(ErrorCode::internal, "a new staging folder is locked by someone else", dir->path());
    return std::pair<std::string, Dir>(n, std::move(dir).value());
  }
  return make_error(ErrorCode::io, "cannot create a staging folder: every name is taken", parent.child(name));
}

}  // namespace

nlohmann::ordered_json manifest_entry(const ClipRecord& r, const std::string& rel,
                                      const std::optional<nlohmann::json>& provenance) {
  nlohmann::ordered_json e;
  if (!rel.empty()) e["path"] = rel;
  e["id"] = r.id;
  e["name"] = r.name;
  e["action"] = r.action;
  e["style"] = r.style;
  e["take"] = r.take;
  e["origin"] = std::string(origin_name(r.origin));
  e["fps"] = r.fps;
  e["frame_time"] = r.frame_time;
  e["frame_count"] = r.frame_count;
  e["content_hash"] = r.hash;
  e["skeleton_hash"] = r.skeleton_hash;
  if (r.source_path) e["source_path"] = *r.source_path;
  if (provenance) e["provenance"] = *provenance;
  return e;
}

nlohmann::ordered_json manifest_head(const std::string& format, const std::string& corpus_path) {
  nlohmann::ordered_json m;
  m["format"] = format;
  m["format_version"] = 1;
  m["tool"] = kToolName;
  m["version"] = kVersion;
  m["commit"] = kGitCommit;
  m["corpus"] = corpus_path;
  return m;
}

std::string corpus_digest(std::span<const ClipRecord> clips) {
  std::vector<std::string> lines;
  lines.reserve(clips.size());
  for (const ClipRecord& r : clips)
    lines.push_back(r.hash + ' ' + r.action + ' ' + r.style + ' ' + r.take + ' ' + std::string(origin_name(r.origin)) +
                    '\n');
  std::sort(lines.begin(), lines.end());
  Sha256 h;
  h.update("stylefill-corpus-digest-v1\n");
  for (const std::string& l : lines) h.update(l);
  return h.hex();
}

namespace {

// `doc` in the portable form (bvh/portable.hpp); `renames` gets the joints it renamed,
// {stored: portable} in joint order. Two names that would become one are refused,
// naming the clip.
Result<bvh::BvhDocument> portable_document(const bvh::BvhDocument& doc, const ClipRecord& r,
                                           nlohmann::ordered_json& renames) {
  auto p = bvh::portable_clip(doc);
  if (!p.ok()) {
    Error e = p.take_error();
    e.message = "cannot write clip '" + r.name + "' in the portable form: " + e.message;
    return e;
  }
  renames = nlohmann::ordered_json::object();
  for (const bvh::JointRename& j : p->renamed) renames[j.stored] = j.portable;
  return std::move(p->doc);
}

// Writes every clip and the manifest into `staging`; nothing there is visible as OUTDIR yet.
Result<ExportReport> write_export(const Corpus& corpus, const Dir& staging, const std::string& outdir,
                                  const ExportOptions& options) {
  // One snapshot for the clip list, every clip and the manifest.
  SF_ASSIGN(const sql::ReadTransaction snapshot, sql::ReadTransaction::begin(corpus.database()));
  ClipFilter filter;
  if (options.generated_only) filter.origin = Origin::generated;
  SF_ASSIGN(const std::vector<ClipRecord> records, corpus.list_clips(filter));
  SF_ASSIGN(const std::optional<std::string> neutral, corpus.neutral_style());

  int written = 0;
  nlohmann::ordered_json clips = nlohmann::ordered_json::array();
  for (const ClipRecord& r : records) {
    if (options.cancel && options.cancel->load()) return make_error(ErrorCode::interrupted, "export interrupted", outdir);
    SF_TRY(check_path_labels(r, corpus.path()));
    SF_ASSIGN(const Dir action_dir, staging.subdir(r.action, /*create=*/true));
    SF_ASSIGN(const Dir style_dir, action_dir.subdir(r.style, /*create=*/true));
    const std::string rel = r.action + "/" + r.style + "/" + r.name + ".bvh";
    SF_ASSIGN(const motion::Animation anim, corpus.load_animation(r.id));
    bvh::BvhDocument doc = motion::to_document(anim);
    doc.source = corpus.path() + " clip " + std::to_string(r.id);
    SF_TRY(doc.validate());  // every number written is finite
    nlohmann::ordered_json joint_renames;
    if (options.portable) {
      SF_ASSIGN(doc, portable_document(doc, r, joint_renames));
    }
    SF_TRY(style_dir.write_new_file(r.name + ".bvh", bvh::write_bvh(doc)));
    SF_ASSIGN(const std::optional<nlohmann::json> provenance, corpus.provenance(r.id));
    clips.push_back(manifest_entry(r, rel, provenance));
    clips.back()["form"] = options.portable ? "portable" : "stored";
    if (options.portable) clips.back()["joint_renames"] = std::move(joint_renames);
    ++written;
    if (options.progress) options.progress(written, static_cast<int>(records.size()));
  }

  ExportReport rep;
  rep.clips = static_cast<int>(records.size());
  rep.digest = corpus_digest(records);
  nlohmann::ordered_json m = manifest_head("stylefill-export", corpus.path());
  m["neutral_style"] = neutral.value_or(std::string(kDefaultNeutralStyle));
  m["generated_only"] = options.generated_only;
  m["form"] = options.portable ? "portable" : "stored";
  m["corpus_digest"] = rep.digest;
  m["clip_count"] = rep.clips;
  m["clips"] = std::move(clips);
  SF_TRY(staging.write_new_file("manifest.json",
                                m.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n"));
  return rep;
}

}  // namespace

Result<ExportReport> export_corpus(const Corpus& corpus, const std::string& outdir, const ExportOptions& options) {
  const fs::path out(outdir);
  SF_ASSIGN(const Target target, inspect_outdir(outdir, options.force));
  SF_TRY(remove_stale_staging(target.parent, target.name));
  SF_ASSIGN(auto made, make_staging(target.parent, target.name));
  const std::string staging_name = std::move(made.first);
  const Dir staging = std::move(made.second);
  // Any failure from here on removes the staging folder; OUTDIR was never touched.
  auto unchanged = [&](Error e) {
    const Status cleaned = target.parent.remove_tree(staging_name);
    e.message += "; " + outdir + " was left as it was";
    if (!cleaned.ok()) e.message += " (the staging folder " + staging.path() + " could not be removed: " +
                                    cleaned.error().message + ")";
    return e;
  };
  if (target.exists)  // the replacement keeps the folder's permission bits
    if (Status st = staging.set_mode(target.identity.mode); !st.ok()) return unchanged(st.take_error());
  auto rep = write_export(corpus, staging, outdir, options);
  if (!rep.ok()) return unchanged(rep.take_error());
  if (Status st = staging.sync_filesystem(); !st.ok()) return unchanged(st.take_error());
  if (options.cancel && options.cancel->load())
    return unchanged(make_error(ErrorCode::interrupted, "export interrupted", outdir));
  // The one step that makes the new export visible: a rename into a free name, or an
  // atomic swap with the old export, which then goes.
  const auto mode = target.exists ? Dir::Rename::exchange : Dir::Rename::no_replace;
  if (Status st = target.parent.rename(staging_name, target.name, mode); !st.ok()) return unchanged(st.take_error());
  if (target.exists) {
    // What came out must be the folder inspected, and as empty as it was (a file put
    // into an empty OUTDIR during the export is the user's): else swap back and stop.
    std::string changed;
    auto was = target.parent.identity(staging_name);
    if (!was.ok() || !(*was == target.identity)) changed = "was replaced by another folder";
    if (changed.empty() && target.empty) {
      auto old = target.parent.subdir(staging_name, /*create=*/false);
      auto names = old.ok() ? old->list() : Result<std::vector<std::string>>(old.take_error());
      if (!names.ok() || !names->empty()) changed = "got files while the export was written";
    }
    if (!changed.empty()) {
      if (Status back = target.parent.rename(staging_name, target.name, Dir::Rename::exchange); !back.ok())
        return make_error(ErrorCode::io, outdir + " " + changed + ", and swapping it back failed (" +
                                             back.error().message + "); the new export is in " + outdir +
                                             " and the previous content in " + staging.path(),
                          outdir);
      return unchanged(make_error(ErrorCode::conflict, "the folder " + changed + "; the new export was not put in place",
                                  outdir));
    }
  }
  // The new export is in place from here on: problems are warnings, never "unchanged".
  if (Status st = target.parent.sync(); !st.ok())
    rep->warnings.push_back("the export is in place but may not be durable yet: " + st.error().message);
  if (target.exists) {
    if (Status st = target.parent.remove_tree(staging_name); !st.ok())
      rep->warnings.push_back("the previous export, moved to " + staging.path() +
                              ", could not be removed: " + st.error().message);
  }
  rep->manifest_path = (out / "manifest.json").string();
  return rep;
}

}  // namespace stylefill::corpus
