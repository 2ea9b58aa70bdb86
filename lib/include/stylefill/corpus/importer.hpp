#pragma once
// Importing BVH files into a corpus. Each file is read, labelled and stored on its
// own (one transaction per file), so a bad file is reported and skipped while the
// rest go in; in strict mode every file is parsed first and all are stored in one
// transaction, or none is. Files whose content is already stored are skipped.
// Callers that may run beside an enhance hold a WriterLock (corpus/lock.hpp) first,
// as `stylefill import` does.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/corpus/labels.hpp"

namespace stylefill::corpus {

// Every BVH file named by `paths`: files as given (any extension), folders searched
// recursively for *.bvh (any case, symlinked folders not followed), sorted by path
// and without repeats. A path that does not exist is an error naming it.
Result<std::vector<std::string>> collect_bvh_files(const std::vector<std::string>& paths);

struct ImportOptions {
  bool strict = false;
  // Called after each file with (files done, files in all).
  std::function<void(std::size_t, std::size_t)> progress;
  // Checked between files; when it turns true the import stops (files stored so far
  // stay stored, except in strict mode where nothing is).
  const std::atomic<bool>* cancel = nullptr;
  // Called for each new clip once it is committed, in id order, with the animation it
  // was stored from: a caller keeps derived data current without reading the clip back
  // (`stylefill import` extends the analysis cache's rotation-reference sums).
  std::function<void(const InsertOutcome&, const ClipLabels&, const motion::Animation&)> stored;
  // A file whose (action, style, take) is a stored captured clip of other content
  // replaces that clip (NewClip::replace) instead of being rejected.
  bool replace = false;
};

enum class FileStatus {
  imported,      // stored as a new clip
  duplicate,     // the same content was already stored: skipped
  rejected,      // unreadable, malformed, badly labelled, or clashing with a stored clip
  not_imported,  // strict mode: fine, but not stored because another file was rejected
};

struct FileResult {
  std::string file;
  FileStatus status = FileStatus::not_imported;
  std::int64_t clip_id = 0;   // the new clip, or the stored one it duplicates
  std::int64_t replaced = 0;  // ImportOptions::replace: the clip it replaced, or 0
  std::optional<Error> error; // why it was rejected (file:line:col: reason)
};

struct ImportReport {
  std::vector<FileResult> files;  // in the order given
  int imported = 0;
  int replaced = 0;               // of the imported: clips that replaced a stored one
  int skipped = 0;                // duplicates
  int rejected = 0;
  bool interrupted = false;       // cancel was observed; later files were not looked at
};

// Reads one file and builds its animation and labels; errors name the file.
struct ParsedClip {
  motion::Animation animation;
  ClipLabels labels;
};
Result<ParsedClip> read_clip(const std::string& file, const Labeler& labeler);

// Imports `files` (see collect_bvh_files). Problems with a file become rejections
// in the report; only database failures are returned as an Error.
Result<ImportReport> import_files(Corpus& corpus, std::span<const std::string> files, const Labeler& labeler,
                                  const ImportOptions& options = {});

}  // namespace stylefill::corpus
