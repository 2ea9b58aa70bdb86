#include "stylefill/report/html.hpp"

#include <cassert>

#include "stylefill/generated/report_assets.hpp"

namespace stylefill::report {

namespace {

// Replaces the one occurrence of `mark` in `page`.
void fill(std::string& page, std::string_view mark, std::string_view text) {
  const auto at = page.find(mark);
  assert(at != std::string::npos && page.find(mark, at + 1) == std::string::npos);
  page.replace(at, mark.size(), text);
}

}  // namespace

std::string render_html(const nlohmann::json& data) {
  const std::string json = data.dump(-1, ' ', /*ensure_ascii=*/true);
  std::string safe;
  safe.reserve(json.size() + json.size() / 64);
  for (const char c : json) {
    if (c == '<')
      safe += "\\u003c";
    else
      safe += c;
  }
  std::string page(report_assets::report_html);
  // The data last: it is the largest and could, in theory, contain a later mark.
  fill(page, "/*@STYLE@*/", report_assets::report_css);
  fill(page, "/*@SCRIPT@*/", report_assets::report_js);
  fill(page, "/*@DATA@*/", safe);
  return page;
}

}  // namespace stylefill::report
