#include "stylefill/base/csv.hpp"

namespace stylefill {

Result<std::vector<CsvRow>> parse_csv(std::string_view text, const std::string& source) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  std::vector<CsvRow> rows;
  CsvRow row;
  std::string field;
  int line = 1, col = 1;
  bool in_quotes = false, after_quote = false, row_has_content = false;
  int quote_line = 0, quote_col = 0;
  auto fail = [&](const std::string& why, int l, int c) { return make_error(ErrorCode::parse, why, source, l, c); };
  auto end_field = [&] {
    row.fields.push_back(std::move(field));
    field.clear();
    after_quote = false;
  };
  auto end_row = [&] {
    if (row_has_content) {
      end_field();
      rows.push_back(std::move(row));
    }
    row = CsvRow{};
    field.clear();
    after_quote = false;
    row_has_content = false;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\0') return fail("NUL byte: this is not a text file", line, col);
    if (!row_has_content) {
      row.line = line;
      row_has_content = c != '\n' && !(c == '\r' && i + 1 < text.size() && text[i + 1] == '\n');
    }
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
          ++col;
        } else {
          in_quotes = false;
          after_quote = true;
        }
      } else {
        field += c;
      }
    } else if (c == ',') {
      end_field();
    } else if (c == '\n' || (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) {
      if (c == '\r') ++i;
      end_row();
    } else if (after_quote) {
      return fail("unexpected character after a closing quote (a field is either quoted entirely or not at all)",
                  line, col);
    } else if (c == '"') {
      if (!field.empty()) return fail("quote inside an unquoted field (quote the whole field and double the quote)", line, col);
      in_quotes = true;
      quote_line = line;
      quote_col = col;
    } else {
      field += c;
    }
    if (c == '\n' || (c == '\r' && text[i] == '\n')) {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  if (in_quotes) return fail("quoted field is never closed", quote_line, quote_col);
  end_row();
  return rows;
}

}  // namespace stylefill
