#pragma once
// The report page: one self-contained HTML file (inline CSS and JavaScript, the data
// as JSON in a <script type="application/json">, no network access), from the
// templates in lib/src/report/assets embedded at build time.

#include <nlohmann/json.hpp>
#include <string>

namespace stylefill::report {

// The page for `data` (report/model.hpp). Every '<' of the JSON is written as
// \u003c, so no string in the data can close the script element.
std::string render_html(const nlohmann::json& data);

}  // namespace stylefill::report
