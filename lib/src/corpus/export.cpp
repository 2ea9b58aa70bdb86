#include "stylefill/corpus/export.hpp"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "stylefill/base/fs.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/bvh/writer.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/motion/builder.hpp"

namespace stylefill::corpus {

namespace fs = std::filesystem;

namespace {

Error io_error(const fs::path& p, const std::string& why) { return make_error(ErrorCode::io, why, p.string()); }

// `dir` as a real folder: created when missing, refused when it is a symbolic link
// (which could point outside OUTDIR) or anything but a folder.
Status ensure_real_dir(const fs::path& dir) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (fs::is_symlink(st)) return io_error(dir, "is a symbolic link; export does not follow links");
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) return io_error(dir, "exists and is not a folder");
    return {};
  }
  if (!fs::create_directory(dir, ec) && ec) return io_error(dir, "cannot create folder: " + ec.message());
  return {};
}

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

Status prepare_outdir(const fs::path& out, bool force) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(out, ec);
  if (fs::is_symlink(st)) return io_error(out, "is a symbolic link; give the real folder to export into");
  if (!fs::exists(st)) {
    fs::create_directories(out, ec);
    if (ec) return io_error(out, "cannot create folder: " + ec.message());
    return {};
  }
  if (!fs::is_directory(st)) return io_error(out, "exists and is not a folder");
  const bool empty = fs::is_empty(out, ec);
  if (ec) return io_error(out, "cannot list folder: " + ec.message());
  if (!empty && !force)
    return make_error(ErrorCode::conflict, "folder is not empty (force writes into it)", out.string());
  // An old manifest would make a half-written export look complete.
  const fs::path manifest = out / "manifest.json";
  if (fs::exists(fs::symlink_status(manifest, ec)) && !fs::remove(manifest, ec))
    return io_error(manifest, "cannot remove the old manifest: " + ec.message());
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

Result<ExportReport> export_corpus(const Corpus& corpus, const std::string& outdir, const ExportOptions& options) {
  const fs::path out(outdir);
  SF_TRY(prepare_outdir(out, options.force));
  ClipFilter filter;
  if (options.generated_only) filter.origin = Origin::generated;
  SF_ASSIGN(const std::vector<ClipRecord> records, corpus.list_clips(filter));
  SF_ASSIGN(const std::optional<std::string> neutral, corpus.neutral_style());

  nlohmann::ordered_json clips = nlohmann::ordered_json::array();
  for (const ClipRecord& r : records) {
    if (options.cancel && options.cancel->load())
      return make_error(ErrorCode::interrupted, "export interrupted; no manifest was written", outdir);
    SF_TRY(check_path_labels(r, corpus.path()));
    SF_TRY(ensure_real_dir(out / r.action));
    SF_TRY(ensure_real_dir(out / r.action / r.style));
    const std::string rel = r.action + "/" + r.style + "/" + r.name + ".bvh";
    const fs::path target = out / r.action / r.style / (r.name + ".bvh");
    std::error_code ec;
    if (fs::is_directory(fs::symlink_status(target, ec))) return io_error(target, "is a folder, not a clip file");
    SF_ASSIGN(const motion::Animation anim, corpus.load_animation(r.id));
    // write_bvh_file renames a new file into place, replacing (never following) a link.
    SF_TRY(bvh::write_bvh_file(target.string(), motion::to_document(anim)));
    SF_ASSIGN(const std::optional<nlohmann::json> provenance, corpus.provenance(r.id));
    clips.push_back(manifest_entry(r, rel, provenance));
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
  m["corpus_digest"] = rep.digest;
  m["clip_count"] = rep.clips;
  m["clips"] = std::move(clips);
  rep.manifest_path = (out / "manifest.json").string();
  SF_TRY(write_file_atomic(rep.manifest_path, m.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n"));
  return rep;
}

}  // namespace stylefill::corpus
