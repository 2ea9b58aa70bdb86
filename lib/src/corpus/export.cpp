#include "stylefill/corpus/export.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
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

// Where the export lands: OUTDIR's parent (created when missing, followed as given)
// and OUTDIR's own name in it, never a symbolic link. A non-empty OUTDIR is replaced
// only with force, and only when it is a finished stylefill export (its manifest.json
// says so): force must never delete a folder the user keeps other things in.
struct Target {
  Dir parent;
  std::string name;
  bool exists = false;
};

Result<Target> inspect_outdir(const fs::path& out, bool force) {
  fs::path abs = out.lexically_normal();
  if (abs.filename().empty()) abs = abs.parent_path();  // "out/" names "out"
  const std::string name = abs.filename().string();
  if (name.empty() || name == "." || name == "..")
    return io_error(out, "give the export folder by name (not '.', '..' or '/')");
  const fs::path parent = abs.has_parent_path() ? abs.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::exists(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) return io_error(parent, "cannot create folder: " + ec.message());
  }
  SF_ASSIGN(Dir parent_dir, Dir::open(parent.string(), /*follow_last=*/true));
  SF_ASSIGN(const Dir::Kind kind, parent_dir.kind(name));
  if (kind == Dir::Kind::link) return io_error(out, "is a symbolic link; give the real folder to export into");
  if (kind != Dir::Kind::missing && kind != Dir::Kind::folder) return io_error(out, "exists and is not a folder");
  Target t{std::move(parent_dir), name, kind == Dir::Kind::folder};
  if (!t.exists) return t;
  SF_ASSIGN(const Dir old, t.parent.subdir(name, /*create=*/false));
  SF_ASSIGN(const std::vector<std::string> names, old.list());
  if (names.empty()) return t;
  if (!force) return make_error(ErrorCode::conflict, "folder is not empty (force replaces an earlier export)", out.string());
  SF_ASSIGN(const Dir::Kind mk, old.kind("manifest.json"));
  bool is_export = false;
  if (mk == Dir::Kind::file) {
    auto text = read_file(old.child("manifest.json"), std::size_t{1} << 30);
    if (text.ok()) {
      const nlohmann::json m = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
      is_export = m.is_object() && m.value("format", std::string()) == "stylefill-export";
    }
  }
  if (!is_export)
    return make_error(ErrorCode::conflict,
                      "folder is not empty and is not a finished stylefill export (no stylefill manifest.json), so "
                      "force will not replace it; remove it or export into a new folder",
                      out.string());
  return t;
}

// The staging folder beside OUTDIR: ".NAME.stylefill-export-PID". Ones left by a
// process that no longer runs (a killed export) are removed before a new one starts.
constexpr std::string_view kStagingTag = ".stylefill-export-";

std::string staging_prefix(const std::string& name) { return "." + name + std::string(kStagingTag); }

Status remove_stale_staging(const Dir& parent, const std::string& name) {
  SF_ASSIGN(const std::vector<std::string> names, parent.list());
  const std::string prefix = staging_prefix(name);
  for (const std::string& n : names) {
    if (n.rfind(prefix, 0) != 0) continue;
    const std::string digits = n.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    if (pid == ::getpid() || (::kill(pid, 0) != 0 && errno == ESRCH)) SF_TRY(parent.remove_tree(n));
  }
  return {};
}

nlohmann::ordered_json manifest_entry(const ClipRecord& r, const std::string& rel,
                                      const std::optional<nlohmann::json>& provenance) {
  nlohmann::ordered_json e;
  e["path"] = rel;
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

}  // namespace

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
    // Every number written is finite and every joint name is one that readers bind.
    SF_TRY(doc.validate());
    if (options.portable) doc = bvh::make_portable(doc);
    SF_TRY(style_dir.write_new_file(r.name + ".bvh", bvh::write_bvh(doc)));
    SF_ASSIGN(const std::optional<nlohmann::json> provenance, corpus.provenance(r.id));
    clips.push_back(manifest_entry(r, rel, provenance));
    clips.back()["form"] = options.portable ? "portable" : "stored";
    ++written;
    if (options.progress) options.progress(written, static_cast<int>(records.size()));
  }

  ExportReport rep;
  rep.clips = static_cast<int>(records.size());
  rep.digest = corpus_digest(records);
  nlohmann::ordered_json m;
  m["format"] = "stylefill-export";
  m["format_version"] = 1;
  m["tool"] = kToolName;
  m["version"] = kVersion;
  m["commit"] = kGitCommit;
  m["corpus"] = corpus.path();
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
  SF_ASSIGN(const Target target, inspect_outdir(out, options.force));
  SF_TRY(remove_stale_staging(target.parent, target.name));
  const std::string staging_name = staging_prefix(target.name) + std::to_string(::getpid());
  SF_ASSIGN(const Dir staging, target.parent.subdir(staging_name, /*create=*/true));
  // Any failure from here on removes the staging folder; OUTDIR was never touched.
  auto unchanged = [&](Error e) {
    const Status cleaned = target.parent.remove_tree(staging_name);
    e.message += "; " + outdir + " was left as it was";
    if (!cleaned.ok()) e.message += " (the staging folder " + staging.path() + " could not be removed: " +
                                    cleaned.error().message + ")";
    return e;
  };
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
    if (Status st = target.parent.remove_tree(staging_name); !st.ok())
      rep->warnings.push_back("the previous export, moved to " + staging.path() +
                              ", could not be removed: " + st.error().message);
  }
  rep->manifest_path = (out / "manifest.json").string();
  return rep;
}

}  // namespace stylefill::corpus
