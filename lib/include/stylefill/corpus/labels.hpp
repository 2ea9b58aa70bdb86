#pragma once
// Where an imported clip's labels come from: a file-name template
// ("dataset-1_{action}_{style}_{take}.bvh") or a CSV file listing
// path,action,style[,take]. Either way every label is validated (base/label.hpp)
// before anything touches the database, and errors name the file (and CSV line).

#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "stylefill/base/name_template.hpp"
#include "stylefill/base/result.hpp"

namespace stylefill::corpus {

// The file-name convention of the Bandai-Namco corpus, used when no other is given.
inline constexpr std::string_view kDefaultNameTemplate = "dataset-1_{action}_{style}_{take}.bvh";

// A clip's validated labels. action, style and take are lower-case labels; name is
// the export file stem (the source file's stem, case kept).
struct ClipLabels {
  std::string name;
  std::string action;
  std::string style;
  std::string take;
};

// Validates and lower-cases raw labels; `source` (and `line`) name where they came from.
Result<ClipLabels> make_labels(std::string_view name, std::string_view action, std::string_view style,
                               std::string_view take, const std::string& source, int line = 0);

// Assigns labels to BVH files by template or CSV.
class Labeler {
 public:
  // Template with {action} and {style}, optionally {take} and *; no other
  // placeholders, no '/'. Without {take} the take is the file stem.
  static Result<Labeler> from_template(std::string_view text);
  // Reads a CSV with a header naming the columns path, action, style and optionally
  // take (in any order). Paths are relative to the CSV file's folder.
  static Result<Labeler> from_csv_file(const std::string& csv_path);
  // The same from text already read; `csv_path` locates relative paths and names errors.
  static Result<Labeler> from_csv_text(std::string_view text, const std::string& csv_path);

  // The labels of one BVH file, or an error naming it (no template match, not in the
  // CSV, invalid label or name).
  Result<ClipLabels> label(const std::string& file) const;

 private:
  struct Row {
    std::string action, style;
    std::optional<std::string> take;
  };
  std::optional<NameTemplate> template_;
  std::string csv_path_;
  std::map<std::string, Row> rows_;  // by normalised absolute path
};

}  // namespace stylefill::corpus
