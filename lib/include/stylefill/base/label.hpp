#pragma once
// Validation of the short names that become folder and file names on export:
// labels (action, style, take) and clip names. Nothing that passes can contain a
// path separator, start with '.', or hold a byte outside printable ASCII.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "stylefill/base/result.hpp"

namespace stylefill {

inline constexpr std::size_t kMaxLabelLength = 64;
inline constexpr std::size_t kMaxClipNameLength = 128;

// Lower-cases `raw` (ASCII only) and checks it against [a-z0-9][a-z0-9_-]*, at most
// kMaxLabelLength characters. `kind` ("action", "style", "take") and `source` (the
// file the label came from) go into the error, e.g.
// "foo.bvh: style label 'Kick!': labels may only contain a-z, 0-9, '_' and '-'".
Result<std::string> normalize_label(std::string_view raw, std::string_view kind, const std::string& source,
                                    int line = 0);

// Checks a clip name (the export file stem) against [A-Za-z0-9][A-Za-z0-9._-]*, at most
// kMaxClipNameLength characters. Case is kept.
Status validate_clip_name(std::string_view name, const std::string& source, int line = 0);

// Parses a list of cells, "walk:angry,kick:old", into (action, style) pairs, for the
// options that take one (`report --cells`, `eval --holdout`; `option` names it in the
// error). Labels are normalized as import does; an empty item, a missing ':' or a bad
// label is a usage error.
Result<std::vector<std::pair<std::string, std::string>>> parse_cell_list(std::string_view text,
                                                                         const std::string& option);

// `text` made safe to quote in a message: control and non-ASCII bytes as \xNN, and
// cut to `max_chars` with "..." appended.
std::string printable(std::string_view text, std::size_t max_chars = 40);

}  // namespace stylefill
