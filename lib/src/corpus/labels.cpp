#include "stylefill/corpus/labels.hpp"

#include <filesystem>

#include "stylefill/base/csv.hpp"
#include "stylefill/base/fs.hpp"
#include "stylefill/base/label.hpp"

namespace stylefill::corpus {

namespace fs = std::filesystem;

namespace {
// One spelling per file, however it was named: absolute, "..", "." and symlinks resolved.
std::string path_key(const fs::path& p) {
  std::error_code ec;
  fs::path abs = fs::absolute(p, ec);
  if (ec) abs = p;
  fs::path canon = fs::weakly_canonical(abs, ec);
  return (ec ? abs.lexically_normal() : canon).string();
}

constexpr std::size_t kMaxCsvBytes = std::size_t{64} << 20;
}  // namespace

Result<ClipLabels> make_labels(std::string_view name, std::string_view action, std::string_view style,
                               std::string_view take, const std::string& source, int line) {
  ClipLabels out;
  SF_ASSIGN(out.action, normalize_label(action, "action", source, line));
  SF_ASSIGN(out.style, normalize_label(style, "style", source, line));
  SF_ASSIGN(out.take, normalize_label(take, "take", source, line));
  SF_TRY(validate_clip_name(name, source, line));  // last: the stem usually holds the labels above
  out.name = std::string(name);
  return out;
}

Result<Labeler> Labeler::from_template(std::string_view text) {
  SF_ASSIGN(NameTemplate t, NameTemplate::parse(text));
  auto fail = [&](const std::string& why) {
    return make_error(ErrorCode::usage, "name template '" + std::string(text) + "': " + why);
  };
  if (text.find('/') != std::string_view::npos || text.find('\\') != std::string_view::npos)
    return fail("it matches file names, so it may not contain '/' or '\\'");
  for (const std::string& name : t.placeholder_names())
    if (name != "action" && name != "style" && name != "take")
      return fail("unknown placeholder {" + name + "} (use {action}, {style}, {take} or *)");
  if (!t.has("action") || !t.has("style")) return fail("it needs both {action} and {style}");
  Labeler l;
  l.template_ = std::move(t);
  return l;
}

Result<Labeler> Labeler::from_csv_file(const std::string& csv_path) {
  SF_ASSIGN(const std::string text, read_file(csv_path, kMaxCsvBytes));
  return from_csv_text(text, csv_path);
}

Result<Labeler> Labeler::from_csv_text(std::string_view text, const std::string& csv_path) {
  SF_ASSIGN(const std::vector<CsvRow> rows, parse_csv(text, csv_path));
  auto fail = [&](const std::string& why, int line) {
    return make_error(ErrorCode::parse, why, csv_path, line);
  };
  if (rows.empty()) return fail("the labels file is empty (it needs a header: path,action,style[,take])", 1);
  int col_path = -1, col_action = -1, col_style = -1, col_take = -1;
  const CsvRow& header = rows.front();
  for (std::size_t i = 0; i < header.fields.size(); ++i) {
    std::string h = header.fields[i];
    for (char& c : h)
      if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    int* slot = h == "path" ? &col_path : h == "action" ? &col_action : h == "style" ? &col_style
              : h == "take" ? &col_take : nullptr;
    if (!slot) return fail("unknown column '" + printable(header.fields[i]) + "' (expected path, action, style, take)", header.line);
    if (*slot >= 0) return fail("column '" + h + "' appears twice", header.line);
    *slot = static_cast<int>(i);
  }
  if (col_path < 0 || col_action < 0 || col_style < 0)
    return fail("the header must name the columns path, action and style (take is optional)", header.line);
  Labeler l;
  l.csv_path_ = csv_path;
  const fs::path base = fs::path(csv_path).parent_path();
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const CsvRow& row = rows[r];
    if (row.fields.size() != header.fields.size())
      return fail("row has " + std::to_string(row.fields.size()) + " fields, the header has " +
                      std::to_string(header.fields.size()),
                  row.line);
    const std::string& path = row.fields[col_path];
    if (path.empty()) return fail("empty path", row.line);
    Row out;
    SF_ASSIGN(out.action, normalize_label(row.fields[col_action], "action", csv_path, row.line));
    SF_ASSIGN(out.style, normalize_label(row.fields[col_style], "style", csv_path, row.line));
    if (col_take >= 0) {
      SF_ASSIGN(out.take, normalize_label(row.fields[col_take], "take", csv_path, row.line));
    }
    const fs::path p = fs::path(path).is_absolute() ? fs::path(path) : base / path;
    if (!l.rows_.emplace(path_key(p), std::move(out)).second)
      return fail(std::string("the path '") + printable(path) + "' is listed twice", row.line);
  }
  return l;
}

Result<ClipLabels> Labeler::label(const std::string& file) const {
  const fs::path p(file);
  const std::string stem = p.stem().string();
  if (template_) {
    const std::string filename = p.filename().string();
    const auto fields = template_->match(filename);
    if (!fields)
      return make_error(ErrorCode::validation,
                        "file name does not match the name template '" + template_->text() + "'", file);
    const std::string take = field(*fields, "take").value_or(stem);
    return make_labels(stem, *field(*fields, "action"), *field(*fields, "style"), take, file);
  }
  const auto it = rows_.find(path_key(p));
  if (it == rows_.end())
    return make_error(ErrorCode::validation, "file is not listed in the labels file " + csv_path_, file);
  return make_labels(stem, it->second.action, it->second.style, it->second.take.value_or(stem), file);
}

}  // namespace stylefill::corpus
