#pragma once
// The corpus as one NumPy archive for learning code (`export --format npz`): every
// clip's local joint rotations as unit quaternions (w, x, y, z), local translations,
// root path and foot contacts, concatenated over clips with an index; the skeleton;
// normalisation statistics over captured clips only; and the evaluation's held-out
// splits as index arrays. docs/FORMATS.md lists every array. Loads with
// numpy.load(path) (no pickle); written atomically (base/npz.hpp).

#include <atomic>
#include <functional>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/transfer/foot_plants.hpp"

namespace stylefill::dataset {

// Which held-out splits to write (eval/protocol.hpp's rules).
struct SplitSpec {
  enum class Kind { none, holdout, family };
  Kind kind = Kind::none;
  std::vector<std::pair<std::string, std::string>> cells;  // holdout: the (action, style) cells hidden together
  std::string families;                                    // family: make_families spec; empty: the default rule
};

// Parses "--split" values: "family", "family=SPEC" (make_families' spec, as eval
// --families takes it), or "holdout=ACTION:STYLE,ACTION:STYLE". Errors are usage errors
// naming the bad part.
Result<SplitSpec> parse_split(const std::string& text);

// How export_npz runs (the CLI's `export --format npz` options).
struct NpzOptions {
  SplitSpec split;
  transfer::FootSettings feet;  // the contact rule (the foot cleanup's defaults)
  bool force = false;           // replace an existing file, when it is a stylefill npz
  const std::atomic<bool>* cancel = nullptr;  // checked between clips; the file is left as it was
  std::function<void(int done, int total)> progress;  // after each clip is written
  std::uint64_t zip64_limit = 0xFFFFFFFFull;          // tests only (NpzWriter::Options)
};

// What export_npz wrote.
struct NpzReport {
  int clips = 0, captured = 0, generated = 0;
  std::int64_t frames = 0;
  std::uint64_t bytes = 0;  // size of the archive
  std::string digest;       // corpus_digest of the exported clips
  std::vector<std::string> folds;     // split folds written
  std::vector<std::string> warnings;  // the file is in place, but e.g. its folder's fsync failed
};

// Writes every clip of `corpus` (one skeleton; several are refused, naming two clips of
// different skeletons) to `path`. A non-finite value fails the export naming the clip; a
// holdout cell without captured clips is refused. On any error `path` is as it was.
Result<NpzReport> export_npz(const corpus::Corpus& corpus, const std::string& path, const NpzOptions& options = {});

}  // namespace stylefill::dataset
