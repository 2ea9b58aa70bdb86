#include "stylefill/corpus/export.hpp"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "stylefill/base/fs.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/base/sha256.hpp"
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

// OUTDIR, created when missing, open without following a link at its last component.
// A non-empty OUTDIR needs force; then its old manifest goes first, since it would
// make a half-written export look complete.
Result<Dir> prepare_outdir(const fs::path& out, bool force) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(out, ec);
  if (fs::is_symlink(st)) return io_error(out, "is a symbolic link; give the real folder to export into");
  if (!fs::exists(st)) {
    fs::create_directories(out, ec);
    if (ec) return io_error(out, "cannot create folder: " + ec.message());
  }
  SF_ASSIGN(Dir dir, Dir::open(out.string(), /*follow_last=*/false));
  const bool empty = fs::is_empty(out, ec);
  if (ec) return io_error(out, "cannot list folder: " + ec.message());
  if (!empty && !force)
    return make_error(ErrorCode::conflict, "folder is not empty (force writes into it)", out.string());
  const Status removed = dir.remove_file("manifest.json");
  if (!removed.ok()) return io_error(out / "manifest.json", "cannot remove the old manifest: " + removed.error().message);
  return dir;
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
  SF_ASSIGN(const Dir out_dir, prepare_outdir(out, options.force));
  // One snapshot for the clip list, every clip and the manifest.
  SF_ASSIGN(const sql::ReadTransaction snapshot, sql::ReadTransaction::begin(corpus.database()));
  ClipFilter filter;
  if (options.generated_only) filter.origin = Origin::generated;
  SF_ASSIGN(const std::vector<ClipRecord> records, corpus.list_clips(filter));
  SF_ASSIGN(const std::optional<std::string> neutral, corpus.neutral_style());

  int written = 0;
  auto incomplete = [&](Error e) {
    e.message += "; the export in " + outdir + " is incomplete (no manifest.json was written)";
    return e;
  };
  nlohmann::ordered_json clips = nlohmann::ordered_json::array();
  for (const ClipRecord& r : records) {
    if (options.cancel && options.cancel->load())
      return incomplete(make_error(ErrorCode::interrupted, "export interrupted", outdir));
    if (Status st = check_path_labels(r, corpus.path()); !st.ok()) return incomplete(st.take_error());
    // Each level is opened relative to the one above, never through a link.
    auto action_dir = out_dir.subdir(r.action, /*create=*/true);
    if (!action_dir.ok()) return incomplete(action_dir.take_error());
    auto style_dir = action_dir->subdir(r.style, /*create=*/true);
    if (!style_dir.ok()) return incomplete(style_dir.take_error());
    const std::string rel = r.action + "/" + r.style + "/" + r.name + ".bvh";
    auto anim = corpus.load_animation(r.id);
    if (!anim.ok()) return incomplete(anim.take_error());
    // A link at the file's name is replaced by the new file, never followed.
    if (Status st = style_dir->write_file_atomic(r.name + ".bvh", bvh::write_bvh(motion::to_document(*anim)));
        !st.ok())
      return incomplete(st.take_error());
    auto provenance = corpus.provenance(r.id);
    if (!provenance.ok()) return incomplete(provenance.take_error());
    clips.push_back(manifest_entry(r, rel, *provenance));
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
  m["corpus_digest"] = rep.digest;
  m["clip_count"] = rep.clips;
  m["clips"] = std::move(clips);
  rep.manifest_path = (out / "manifest.json").string();
  if (Status st = out_dir.write_file_atomic(
          "manifest.json", m.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
      !st.ok())
    return incomplete(st.take_error());
  return rep;
}

}  // namespace stylefill::corpus
