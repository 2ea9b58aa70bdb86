#include "stylefill/base/label.hpp"

#include <algorithm>

namespace stylefill {

namespace {

bool is_lower_alnum(char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); }
bool is_alnum(char c) { return is_lower_alnum(c) || (c >= 'A' && c <= 'Z'); }

// Shared shape of both rules: non-empty, bounded, a first character accepted by
// `first_ok`, the rest accepted by it or listed in `extra`. Messages quote `shown`
// (what the user wrote) rather than `text` (what is checked).
template <class FirstOk>
Status check_shape(std::string_view text, std::string_view shown, std::string_view what, std::size_t max_len,
                   FirstOk first_ok, std::string_view extra, std::string_view allowed,
                   const std::string& source, int line) {
  auto fail = [&](const std::string& why) {
    return Status(make_error(ErrorCode::validation, std::string(what) + " '" + printable(shown) + "': " + why,
                             source, line));
  };
  if (text.empty()) return fail("must not be empty");
  if (text.size() > max_len) return fail("is longer than " + std::to_string(max_len) + " characters");
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (first_ok(c)) continue;
    if (i > 0 && extra.find(c) != std::string_view::npos) continue;
    if (i == 0 && extra.find(c) != std::string_view::npos)
      return fail("must start with a letter or a digit");
    return fail(std::string(allowed));
  }
  return {};
}

}  // namespace

std::string printable(std::string_view text, std::size_t max_chars) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (i == max_chars) {
      out += "...";
      break;
    }
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c >= 0x7f) {
      out += "\\x";
      out += digits[c >> 4];
      out += digits[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

Result<std::string> normalize_label(std::string_view raw, std::string_view kind, const std::string& source,
                                    int line) {
  std::string lower(raw);
  for (char& c : lower)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  SF_TRY(check_shape(lower, raw, std::string(kind) + " label", kMaxLabelLength, is_lower_alnum, "_-",
                     "labels may only contain a-z, 0-9, '_' and '-'", source, line));
  return lower;
}

Status validate_clip_name(std::string_view name, const std::string& source, int line) {
  return check_shape(name, name, "clip name", kMaxClipNameLength, is_alnum, "._-",
                     "clip names may only contain A-Z, a-z, 0-9, '.', '_' and '-'", source, line);
}

Result<std::vector<std::pair<std::string, std::string>>> parse_cell_list(std::string_view text,
                                                                         const std::string& option) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view item = text.substr(start, comma - start);
    const std::size_t colon = item.find(':');
    if (item.empty() || colon == std::string_view::npos)
      return make_error(ErrorCode::usage, option + ": '" + printable(item) + "' is not ACTION:STYLE");
    auto action = normalize_label(item.substr(0, colon), "action", option);
    auto style = action.ok() ? normalize_label(item.substr(colon + 1), "style", option) : Result<std::string>("");
    for (auto* r : {&action, &style})
      if (!r->ok()) {
        Error e = r->take_error();
        e.code = ErrorCode::usage;
        return e;
      }
    out.emplace_back(std::move(*action), std::move(*style));
    start = comma + 1;
  }
  return out;
}

}  // namespace stylefill
