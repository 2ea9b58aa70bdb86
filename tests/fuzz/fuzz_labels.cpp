// Fuzz target: where labels come from. The input is "TEMPLATE\nFILE NAME\nCSV TEXT":
// the name template parser and matcher, the label and clip-name rules, the CSV
// parser and the --labels reader on the CSV text.
// Properties: a match puts the name back together when its fields are substituted
// into the template; an accepted label or clip name has the documented shape and is
// a fixed point; printable() prints only printable ASCII; parsed CSV rows written
// back with quotes parse to the same fields; errors carry their location.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "stylefill/base/csv.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/base/name_template.hpp"
#include "stylefill/corpus/labels.hpp"

namespace {

using namespace stylefill;

// Where the CSV "lives": relative paths resolve below a folder that does not exist.
const std::string kCsvPath = "/nonexistent-stylefill-fuzz/labels.csv";

std::string_view take_line(std::string_view& rest) {
  const std::size_t nl = rest.find('\n');
  const std::string_view line = rest.substr(0, nl);
  rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
  return line;
}

bool is_lower_alnum(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); }
bool is_alnum(char c) { return is_lower_alnum(c) || (c >= 'A' && c <= 'Z'); }

// normalize_label: accepted means [a-z0-9][a-z0-9_-]*, at most kMaxLabelLength,
// equal to the input lower-cased, and normalising again changes nothing.
void check_label(std::string_view raw) {
  auto l = normalize_label(raw, "style", "fuzz.csv", 3);
  if (!l.ok()) {
    FUZZ_CHECK(l.error().file == "fuzz.csv" && l.error().line == 3);
    return;
  }
  const std::string& s = *l;
  FUZZ_CHECK(!s.empty() && s.size() <= kMaxLabelLength && s.size() == raw.size());
  FUZZ_CHECK(is_lower_alnum(s[0]));
  FUZZ_CHECK(std::all_of(s.begin(), s.end(), [](char c) { return is_lower_alnum(c) || c == '_' || c == '-'; }));
  for (std::size_t i = 0; i < raw.size(); ++i)
    FUZZ_CHECK(s[i] == raw[i] || (raw[i] >= 'A' && raw[i] <= 'Z' && s[i] == raw[i] - 'A' + 'a'));
  auto again = normalize_label(s, "style", "fuzz.csv");
  FUZZ_CHECK(again.ok() && *again == s);
}

// validate_clip_name: accepted means [A-Za-z0-9][A-Za-z0-9._-]*, at most
// kMaxClipNameLength, so no path separator and no leading dot.
void check_clip_name(std::string_view name) {
  if (!validate_clip_name(name, "fuzz").ok()) return;
  FUZZ_CHECK(!name.empty() && name.size() <= kMaxClipNameLength && is_alnum(name[0]));
  FUZZ_CHECK(std::all_of(name.begin(), name.end(),
                         [](char c) { return is_alnum(c) || c == '.' || c == '_' || c == '-'; }));
}

void check_printable(std::string_view text) {
  const std::string p = printable(text);
  FUZZ_CHECK(std::all_of(p.begin(), p.end(), [](char c) { return c >= 0x20 && c < 0x7f; }));
  FUZZ_CHECK(p.size() <= 4 * 40 + 3);
  const bool plain = std::all_of(text.begin(), text.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
  if (plain && text.size() <= 40) FUZZ_CHECK(p == text);
}

// The template with each placeholder replaced by the matched value at its position;
// checks that the fields come in template order with the placeholders' names.
std::string substitute(std::string_view tpl, const std::vector<NameTemplate::Field>& fields) {
  std::string out;
  std::size_t next = 0;
  for (std::size_t i = 0; i < tpl.size(); ++i) {
    std::string name;
    if (tpl[i] == '*') {
    } else if (tpl[i] == '{') {
      const std::size_t close = tpl.find('}', i);
      name = std::string(tpl.substr(i + 1, close - i - 1));
      i = close;
    } else {
      out += tpl[i];
      continue;
    }
    FUZZ_CHECK(next < fields.size());
    FUZZ_CHECK(fields[next].first == name);
    FUZZ_CHECK(!fields[next].second.empty());
    out += fields[next++].second;
  }
  FUZZ_CHECK(next == fields.size());
  return out;
}

void check_template(std::string_view tpl, std::string_view name) {
  auto t = NameTemplate::parse(tpl);
  if (!t.ok()) {
    FUZZ_CHECK_MSG(t.error().column >= 1 && t.error().column <= static_cast<int>(tpl.size()), t.error().to_string());
    return;
  }
  FUZZ_CHECK(t->text() == tpl);
  if (auto fields = t->match(name)) {
    FUZZ_CHECK(substitute(tpl, *fields) == name);
    for (const auto& [key, value] : *fields) {
      if (!key.empty()) FUZZ_CHECK(t->has(key) && field(*fields, key) == value);
      check_label(value);
    }
  }
  // What import does with it: labels from the template, all valid when accepted.
  auto labeler = corpus::Labeler::from_template(tpl);
  if (!labeler.ok()) return;
  auto labels = labeler->label(std::string(name));
  if (!labels.ok()) return;
  FUZZ_CHECK(validate_clip_name(labels->name, "fuzz").ok());
  for (const std::string* l : {&labels->action, &labels->style, &labels->take}) {
    auto n = normalize_label(*l, "label", "fuzz");
    FUZZ_CHECK(n.ok() && *n == *l);
  }
}

// Every field quoted, quotes doubled, LF line ends.
std::string write_csv(const std::vector<CsvRow>& rows) {
  std::string out;
  for (const CsvRow& row : rows) {
    for (std::size_t i = 0; i < row.fields.size(); ++i) {
      if (i) out += ',';
      out += '"';
      for (char c : row.fields[i]) out += c == '"' ? std::string("\"\"") : std::string(1, c);
      out += '"';
    }
    out += '\n';
  }
  return out;
}

void check_csv(std::string_view text) {
  const long lines = std::count(text.begin(), text.end(), '\n') + 1;
  auto rows = parse_csv(text, "fuzz.csv");
  if (!rows.ok()) {
    const Error& e = rows.error();
    FUZZ_CHECK_MSG(e.file == "fuzz.csv" && e.line >= 1 && e.line <= lines && e.column >= 1, e.to_string());
    return;
  }
  int prev = 0;
  for (const CsvRow& row : *rows) {
    FUZZ_CHECK(row.line > prev && row.line <= lines);
    FUZZ_CHECK(!row.fields.empty());
    prev = row.line;
  }
  const std::string written = write_csv(*rows);
  auto again = parse_csv(written, "rewritten.csv");
  FUZZ_CHECK_MSG(again.ok(), again.ok() ? std::string() : again.error().to_string());
  FUZZ_CHECK(again->size() == rows->size());
  for (std::size_t r = 0; r < rows->size(); ++r) FUZZ_CHECK((*again)[r].fields == (*rows)[r].fields);

  // The --labels reader on the same text.
  auto labeler = corpus::Labeler::from_csv_text(text, kCsvPath);
  if (!labeler.ok()) {
    FUZZ_CHECK_MSG(labeler.error().file == kCsvPath && labeler.error().line >= 1, labeler.error().to_string());
    return;
  }
  // Look up the first listed path (row 1, column "path") and check its labels.
  if (rows->size() < 2) return;
  const auto& header = (*rows)[0].fields;
  const auto col = std::find(header.begin(), header.end(), "path") - header.begin();
  if (col >= static_cast<long>(header.size())) return;  // header spelled "Path" etc.
  const std::string& path = (*rows)[1].fields[col];
  auto labels = labeler->label(path.front() == '/' ? path : "/nonexistent-stylefill-fuzz/" + path);
  if (labels.ok())
    FUZZ_CHECK(validate_clip_name(labels->name, "fuzz").ok());
  else  // listed, so only the file's stem can be refused (as clip name, or as take without a take column)
    FUZZ_CHECK_MSG(labels.error().message.starts_with("clip name") || labels.error().message.starts_with("take label"),
                   labels.error().to_string());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  const std::string_view tpl = take_line(rest);
  const std::string_view name = take_line(rest);
  check_printable(tpl);
  check_label(name);
  check_clip_name(name);
  check_template(tpl, name);
  check_csv(rest);
  return 0;
}
