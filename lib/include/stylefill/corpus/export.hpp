#pragma once
// Exporting a corpus as plain files: OUTDIR/{action}/{style}/{name}.bvh for every
// clip and OUTDIR/manifest.json. The export is written into a staging folder beside
// OUTDIR (".NAME.stylefill-export-PID") and renamed into place in one step, so OUTDIR
// is always either what it was before or the complete new export, even after a crash
// or SIGKILL. Labels are re-validated (they become folder names), and no symbolic link
// is followed below OUTDIR's parent.

#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"

namespace stylefill::corpus {

struct ExportOptions {
  bool generated_only = false;  // only clips with origin 'generated'
  // Write each clip in the portable form (bvh/portable.hpp): constant position channels
  // folded into OFFSETs, so additive readers (three.js) and replacing ones (Blender)
  // agree, and joint names free of property-path syntax (each clip's joint_renames).
  // Off: the stored clip byte for byte, which re-imports to the same content hash.
  bool portable = false;
  bool force = false;  // replace a non-empty OUTDIR that holds a finished stylefill export, as a whole
  const std::atomic<bool>* cancel = nullptr;  // checked between clips; OUTDIR is left as it was
  std::function<void(int done, int total)> progress;  // after each clip file is written
};

struct ExportReport {
  int clips = 0;              // BVH files written
  std::string manifest_path;  // OUTDIR/manifest.json
  std::string digest;         // corpus_digest of the exported clips
  std::vector<std::string> warnings;  // the export is complete, but e.g. the old one could not be removed
};

// Exports `corpus` as `outdir` (its parent is created if missing). Refuses an OUTDIR
// that is a symbolic link or not a folder, and a non-empty one unless `force` and it
// holds a finished stylefill export (a manifest.json with format "stylefill-export"),
// which is then replaced whole: files of the old export not in the new one go. Staging
// folders of killed exports are removed first. Everything is read in one read
// transaction, so an export taken while `enhance` or `import` writes is the corpus as
// it was at one moment. On any error OUTDIR is unchanged and the message says so.
Result<ExportReport> export_corpus(const Corpus& corpus, const std::string& outdir, const ExportOptions& options = {});

// SHA-256 (hex) of "stylefill-corpus-digest-v1\n" followed, for each clip in order of
// content hash, by "<content hash> <action> <style> <take> <origin>\n": it changes when
// any clip's content, labels or origin change, and not with ids or import order.
std::string corpus_digest(std::span<const ClipRecord> clips);

// The first keys of an export manifest: format, format_version 1, tool, version,
// commit, corpus.
nlohmann::ordered_json manifest_head(const std::string& format, const std::string& corpus_path);

// A clip's entry in an export manifest: `rel` (its file, as "path"; omitted when empty),
// id, name, labels, origin, timing, content and skeleton hashes, source path, provenance.
nlohmann::ordered_json manifest_entry(const ClipRecord& r, const std::string& rel,
                                      const std::optional<nlohmann::json>& provenance);

}  // namespace stylefill::corpus
