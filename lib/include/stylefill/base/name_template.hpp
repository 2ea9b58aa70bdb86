#pragma once
// File-name templates such as "dataset-1_{action}_{style}_{take}.bvh": literal text
// with named placeholders {name} and anonymous wildcards *. Matching is a single
// left-to-right scan without backtracking, linear in the name times the literal
// lengths, so hostile names cannot blow up time or stack.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "stylefill/base/result.hpp"

namespace stylefill {

class NameTemplate {
 public:
  // A placeholder's value: its name ("" for *) and the text it matched.
  using Field = std::pair<std::string, std::string>;

  // Parses a template. Placeholder names are [A-Za-z0-9_]+, unique; two placeholders
  // must be separated by literal text (else the split would be ambiguous). '{' only
  // opens a placeholder and '}' only closes one. Errors give the column.
  static Result<NameTemplate> parse(std::string_view text);

  // Splits `name` or returns nullopt. The template's leading literal must be a prefix
  // and its trailing literal a suffix of `name`; between them every placeholder takes
  // the shortest non-empty run up to the next occurrence of the literal that follows
  // it, and the last placeholder takes everything up to the trailing literal.
  // `steps`, when given, receives the byte comparisons made (the linear-time promise
  // is tested on it, not on a clock).
  std::optional<std::vector<Field>> match(std::string_view name, std::size_t* steps = nullptr) const;

  // True when the template has a placeholder called `name`.
  bool has(std::string_view name) const;
  // The names of the named placeholders, in template order (* is not listed).
  std::vector<std::string> placeholder_names() const;
  const std::string& text() const { return text_; }

 private:
  struct Piece {
    bool placeholder = false;
    std::string text;  // the literal, or the placeholder's name ("" for *)
  };
  std::string text_;
  std::vector<Piece> pieces_;  // never two placeholders in a row, never two literals in a row
};

// The value of field `name` in a match, or nullopt.
std::optional<std::string> field(const std::vector<NameTemplate::Field>& fields, std::string_view name);

}  // namespace stylefill
