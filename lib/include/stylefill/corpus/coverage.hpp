#pragma once
// Which (action, style) cells of a corpus hold clips, computed by one GROUP BY
// query (no clip is loaded). An action or style exists when at least one clip has it.

#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"

namespace stylefill::corpus {

// The clips of one cell, by origin.
struct CoverageCell {
  std::string action, style;
  int captured = 0;
  int generated = 0;
};

// A missing cell: no clip at all for this (action, style).
struct MissingCell {
  std::string action, style;
};

struct Coverage {
  std::string neutral;               // the corpus's neutral style (kDefaultNeutralStyle if unset)
  std::vector<std::string> actions;  // sorted (byte order), distinct
  std::vector<std::string> styles;   // sorted (byte order), distinct
  std::vector<CoverageCell> cells;   // non-empty cells, sorted by (action, style)
  std::vector<MissingCell> missing;  // every action x style pair without a clip, same order

  // The cell of (action, style), or nullptr when it is missing.
  const CoverageCell* find(const std::string& action, const std::string& style) const;
};

Result<Coverage> coverage(const Corpus& corpus);

}  // namespace stylefill::corpus
