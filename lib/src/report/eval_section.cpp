#include "stylefill/report/eval_section.hpp"

#include <filesystem>
#include <map>

#include "stylefill/base/base64.hpp"
#include "stylefill/base/fs.hpp"

namespace stylefill::report {

namespace {
constexpr std::size_t kMaxEvalBytes = std::size_t{64} << 20;
}

Result<nlohmann::json> eval_section(const std::string& dir) {
  namespace fs = std::filesystem;
  const std::string path = (fs::path(dir) / "eval.json").string();
  SF_ASSIGN(const std::string text, read_file(path, kMaxEvalBytes));
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return make_error(ErrorCode::parse, "not valid JSON", path);
  if (!j.is_object() || !j.contains("summary") || !j["summary"].is_array())
    return make_error(ErrorCode::validation, "not a stylefill eval report: no \"summary\" array", path);
  for (const auto& row : j["summary"])
    if (!row.is_object() || !row.contains("method") || !row["method"].is_string())
      return make_error(ErrorCode::validation, "a \"summary\" entry has no \"method\" string", path);
  // Per-cell verdicts of one method for the grid: the shipped default ("core" as `eval`
  // names it) when it was evaluated, else the first transfer method; the whole corpus
  // (restricted_k 0); every protocol; the headline judge.
  nlohmann::json cells = nlohmann::json::array();
  std::string method;
  if (j.contains("rows")) {
    if (!j["rows"].is_array()) return make_error(ErrorCode::validation, "\"rows\" is not an array", path);
    for (const auto& row : j["rows"]) {
      for (const char* key : {"protocol", "split", "action", "style", "method"})
        if (!row.is_object() || !row.contains(key) || !row[key].is_string())
          return make_error(ErrorCode::validation, std::string("a \"rows\" entry has no \"") + key + "\" string", path);
      for (const char* key : {"restricted_k", "synth", "synth_hit"})
        if (!row.contains(key) || !row[key].is_number_integer())
          return make_error(ErrorCode::validation, std::string("a \"rows\" entry has no integer \"") + key + "\"", path);
      const std::string m = row["method"].get<std::string>();
      if (m == "core") method = m;
      else if (method.empty() && m != "identity") method = m;
    }
    // One entry per (protocol, cell): the halves of disjoint judges add up.
    std::map<std::string, std::size_t> at;
    for (const auto& row : j["rows"]) {
      if (row["method"] != method || row["restricted_k"] != 0) continue;
      nlohmann::json predicted = row.value("predicted", nlohmann::json::array());
      if (!predicted.is_array()) return make_error(ErrorCode::validation, "a \"rows\" entry's \"predicted\" is not a list", path);
      const std::string key = row["protocol"].get<std::string>() + "\n" + row["action"].get<std::string>() + "\n" +
                              row["style"].get<std::string>();
      const auto it = at.find(key);
      if (it == at.end()) {
        at[key] = cells.size();
        cells.push_back({{"protocol", row["protocol"]}, {"split", row["split"]}, {"action", row["action"]},
                         {"style", row["style"]}, {"synth", row["synth"]}, {"synth_hit", row["synth_hit"]},
                         {"predicted", predicted}});
        continue;
      }
      nlohmann::json& c = cells[it->second];
      c["synth"] = c["synth"].get<int>() + row["synth"].get<int>();
      c["synth_hit"] = c["synth_hit"].get<int>() + row["synth_hit"].get<int>();
      for (const auto& p : predicted) c["predicted"].push_back(p);
    }
  }
  nlohmann::json out = {{"tool", j.value("tool", nlohmann::json::object())},
                        {"method", method},
                        {"cells", cells},
                        {"neutral", j.value("neutral", "")},
                        {"seconds", j.value("seconds", 0.0)},
                        {"summary", j["summary"]},
                        {"table1", j.value("table1", nlohmann::json::object())},
                        {"recognition_svg", nullptr}};
  const std::string svg_path = (fs::path(dir) / "recognition.svg").string();
  std::error_code ec;
  if (fs::exists(svg_path, ec)) {
    SF_ASSIGN(const std::string svg, read_file(svg_path, kMaxEvalBytes));
    out["recognition_svg"] = "data:image/svg+xml;base64," + base64_encode(svg);
  }
  return out;
}

}  // namespace stylefill::report
