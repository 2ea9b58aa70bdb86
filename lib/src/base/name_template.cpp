#include "stylefill/base/name_template.hpp"

#include <algorithm>

namespace stylefill {

namespace {
bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

// First occurrence of the non-empty `lit` in `s` at or after `from` (npos if none),
// adding the byte comparisons made to `steps`: at most (|s| - from) * |lit|.
std::size_t find_counted(std::string_view s, std::string_view lit, std::size_t from, std::size_t& steps) {
  for (std::size_t i = from; i + lit.size() <= s.size(); ++i) {
    std::size_t j = 0;
    while (j < lit.size()) {
      ++steps;
      if (s[i + j] != lit[j]) break;
      ++j;
    }
    if (j == lit.size()) return i;
  }
  return std::string_view::npos;
}
}  // namespace

Result<NameTemplate> NameTemplate::parse(std::string_view text) {
  auto fail = [&](std::size_t pos, const std::string& why) {
    return make_error(ErrorCode::usage, "name template '" + std::string(text) + "': " + why, "", 0,
                      static_cast<int>(pos) + 1);
  };
  NameTemplate t;
  t.text_ = std::string(text);
  std::string literal;
  auto add_placeholder = [&](std::size_t pos, std::string name) -> Status {
    if (!t.pieces_.empty() && literal.empty() && t.pieces_.back().placeholder)
      return fail(pos, "two placeholders in a row need literal text between them");
    if (!literal.empty()) t.pieces_.push_back({false, std::move(literal)});
    literal.clear();
    if (!name.empty())
      for (const Piece& p : t.pieces_)
        if (p.placeholder && p.text == name) return fail(pos, "placeholder {" + name + "} appears twice");
    t.pieces_.push_back({true, std::move(name)});
    return {};
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '*') {
      SF_TRY(add_placeholder(i, ""));
    } else if (c == '{') {
      const std::size_t close = text.find('}', i + 1);
      if (close == std::string_view::npos) return fail(i, "'{' without a closing '}'");
      const std::string_view name = text.substr(i + 1, close - i - 1);
      if (name.empty() || !std::all_of(name.begin(), name.end(), is_name_char))
        return fail(i, "placeholder names may only contain A-Z, a-z, 0-9 and '_'");
      SF_TRY(add_placeholder(i, std::string(name)));
      i = close;
    } else if (c == '}') {
      return fail(i, "'}' without an opening '{'");
    } else {
      literal += c;
    }
  }
  if (!literal.empty()) t.pieces_.push_back({false, std::move(literal)});
  return t;
}

std::optional<std::vector<NameTemplate::Field>> NameTemplate::match(std::string_view name, std::size_t* steps) const {
  std::size_t counted = 0;
  std::size_t& n = steps ? *steps : counted;
  n = 0;
  std::size_t first = 0, last = pieces_.size();
  // Anchor the leading literal at the start and the trailing literal at the end.
  if (first < last && !pieces_[first].placeholder) {
    n += std::min(name.size(), pieces_[first].text.size());
    if (!name.starts_with(pieces_[first].text)) return std::nullopt;
    name.remove_prefix(pieces_[first].text.size());
    ++first;
  }
  if (first < last && !pieces_[last - 1].placeholder) {
    n += std::min(name.size(), pieces_[last - 1].text.size());
    if (!name.ends_with(pieces_[last - 1].text)) return std::nullopt;
    name.remove_suffix(pieces_[last - 1].text.size());
    --last;
  }
  std::vector<Field> out;
  if (first == last) {
    if (!name.empty()) return std::nullopt;  // a template of literals only matches itself
    return out;
  }
  // Pieces [first, last) alternate placeholder, literal, ..., placeholder.
  std::size_t pos = 0;
  for (std::size_t k = first; k < last; k += 2) {
    std::size_t end = name.size();
    if (k + 1 < last) {
      const std::string& lit = pieces_[k + 1].text;
      end = find_counted(name, lit, pos + 1, n);  // pos + 1: the placeholder is not empty
      if (end == std::string_view::npos) return std::nullopt;
    }
    if (end <= pos) return std::nullopt;
    out.emplace_back(pieces_[k].text, std::string(name.substr(pos, end - pos)));
    pos = end + (k + 1 < last ? pieces_[k + 1].text.size() : 0);
  }
  return out;
}

bool NameTemplate::has(std::string_view name) const {
  return std::any_of(pieces_.begin(), pieces_.end(),
                     [&](const Piece& p) { return p.placeholder && p.text == name; });
}

std::vector<std::string> NameTemplate::placeholder_names() const {
  std::vector<std::string> out;
  for (const Piece& p : pieces_)
    if (p.placeholder && !p.text.empty()) out.push_back(p.text);
  return out;
}

std::optional<std::string> field(const std::vector<NameTemplate::Field>& fields, std::string_view name) {
  for (const auto& [k, v] : fields)
    if (k == name) return v;
  return std::nullopt;
}

}  // namespace stylefill
