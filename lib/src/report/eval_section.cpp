#include "stylefill/report/eval_section.hpp"

#include <filesystem>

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
  nlohmann::json out = {{"tool", j.value("tool", nlohmann::json::object())},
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
