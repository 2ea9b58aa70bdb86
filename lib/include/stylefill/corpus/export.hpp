#pragma once
// Exporting a corpus as plain files: OUTDIR/{action}/{style}/{name}.bvh for every
// clip and OUTDIR/manifest.json, written last, so an export without a manifest is
// an incomplete one. Writes only inside OUTDIR: labels are re-validated (they become
// folder names), and no symbolic link is followed below OUTDIR.

#include <atomic>
#include <functional>
#include <span>
#include <string>

#include "stylefill/corpus/corpus.hpp"

namespace stylefill::corpus {

struct ExportOptions {
  bool generated_only = false;  // only clips with origin 'generated'
  bool force = false;           // write into an existing non-empty OUTDIR (replacing files)
  const std::atomic<bool>* cancel = nullptr;  // checked between clips; no manifest when it fires
  std::function<void(int done, int total)> progress;  // after each clip file is written
};

struct ExportReport {
  int clips = 0;              // BVH files written
  std::string manifest_path;  // OUTDIR/manifest.json
  std::string digest;         // corpus_digest of the exported clips
};

// Exports `corpus` into `outdir` (created if missing). Refuses an OUTDIR that is a
// symbolic link or not a folder, and a non-empty one unless `force`; with force an
// old manifest.json is removed before the first clip is written. Everything is read
// in one read transaction, so an export taken while `enhance` or `import` writes is
// the corpus as it was at one moment. An error once writing has begun says that the
// export is incomplete (it has no manifest).
Result<ExportReport> export_corpus(const Corpus& corpus, const std::string& outdir, const ExportOptions& options = {});

// SHA-256 (hex) of "stylefill-corpus-digest-v1\n" followed, for each clip in order of
// content hash, by "<content hash> <action> <style> <take> <origin>\n": it changes when
// any clip's content, labels or origin change, and not with ids or import order.
std::string corpus_digest(std::span<const ClipRecord> clips);

}  // namespace stylefill::corpus
