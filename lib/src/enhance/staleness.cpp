#include "stylefill/enhance/staleness.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <tuple>

#include "stylefill/base/sha256.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::enhance {

std::vector<const transfer::LibraryClip*> style_database_clips(std::span<const transfer::LibraryClip> library,
                                                               const std::string& neutral, const std::string& style,
                                                               const std::string& skeleton) {
  // As StyleDb::build keeps them: the actions with clips in both styles.
  std::map<std::string, std::pair<bool, bool>> has;
  for (const auto& c : library)
    if (c.skeleton == skeleton) {
      if (c.style == neutral) has[c.action].first = true;
      if (c.style == style) has[c.action].second = true;
    }
  std::vector<const transfer::LibraryClip*> out;
  for (const auto& c : library) {
    if (c.skeleton != skeleton || (c.style != neutral && c.style != style)) continue;
    const auto& [n, s] = has.at(c.action);
    if (n && s) out.push_back(&c);
  }
  return out;
}

std::string target_digest(const transfer::LibraryClip& target) { return target.hash; }

std::string style_database_digest(std::span<const transfer::LibraryClip* const> clips) {
  std::vector<const transfer::LibraryClip*> sorted(clips.begin(), clips.end());
  std::sort(sorted.begin(), sorted.end(), [](const transfer::LibraryClip* a, const transfer::LibraryClip* b) {
    return std::tie(a->name, a->action, a->style, a->take) < std::tie(b->name, b->action, b->style, b->take);
  });
  Sha256 h;
  h.update("stylefill-style-database-inputs-v1\n");
  for (const transfer::LibraryClip* c : sorted)
    h.update(c->name + '\t' + c->action + '\t' + c->style + '\t' + c->take + '\t' + c->hash + '\n');
  return h.hex();
}

std::string rotation_reference_digest(const motion::RotationReference& reference) {
  Sha256 h;
  h.update("stylefill-rotation-reference-v1\n" + std::to_string(reference.joint.size()) + "\n");
  for (const Eigen::Quaterniond& q : reference.joint)
    for (int k = 0; k < 4; ++k) hash_double(h, q.coeffs()[k]);
  return h.hex();
}

std::string settings_digest(const transfer::TransferSettings& settings) {
  Sha256 h;
  h.update("stylefill-settings-v1\n" + transfer::to_json(settings).dump() + "\n");
  // The motion settings the JSON leaves out (only the library sets them): the DOFs read them.
  const motion::MotionSettings& m = settings.motion;
  h.update("motion " + std::to_string(m.up_axis) + " " + std::to_string(static_cast<int>(m.rotations)) + " ");
  hash_double(h, m.constant_epsilon);
  return h.hex();
}

nlohmann::json inputs_json(const FillInputs& in) {
  return {{"target", in.target},
          {"style_database", in.style_database},
          {"rotation_reference", in.rotation_reference},
          {"settings", in.settings},
          {"engine", in.engine}};
}

Result<FillInputs> parse_inputs(const std::string& text, const std::string& source) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  auto bad = [&](const std::string& what) { return make_error(ErrorCode::validation, "provenance /inputs: " + what, source); };
  if (!j.is_object()) return bad("not a JSON object");
  FillInputs in;
  for (auto [key, into] : {std::pair<const char*, std::string*>{"target", &in.target},
                           {"style_database", &in.style_database},
                           {"rotation_reference", &in.rotation_reference},
                           {"settings", &in.settings}}) {
    if (!j.contains(key) || !j[key].is_string()) return bad(std::string("/") + key + " missing or not a string");
    *into = j[key].get<std::string>();
  }
  if (!j.contains("engine") || !j["engine"].is_number_integer()) return bad("/engine missing or not an integer");
  if (j["engine"].get<std::int64_t>() < 1 || j["engine"].get<std::int64_t>() > std::numeric_limits<int>::max())
    return bad("/engine " + j["engine"].dump() + " is not a fill engine version (1 to " + std::to_string(std::numeric_limits<int>::max()) + ")");
  in.engine = static_cast<int>(j["engine"].get<std::int64_t>());
  return in;
}

const char* to_string(StaleReason r) {
  switch (r) {
    case StaleReason::target_changed: return "target_changed";
    case StaleReason::target_removed: return "target_removed";
    case StaleReason::cell_captured: return "cell_captured";
    case StaleReason::cell_unfillable: return "cell_unfillable";
    case StaleReason::style_database: return "style_database";
    case StaleReason::rotation_reference: return "rotation_reference";
    case StaleReason::settings: return "settings";
    case StaleReason::engine: return "engine";
    case StaleReason::engine_newer: return "engine_newer";
    case StaleReason::unrecorded: return "unrecorded";
  }
  return "?";
}

nlohmann::json reasons_json(std::span<const StaleReason> reasons) {
  nlohmann::json out = nlohmann::json::array();
  for (const StaleReason r : reasons) out.push_back(to_string(r));
  return out;
}

std::vector<StaleReason> stale_reasons(const FillInputs& recorded, const FillInputs& current) {
  std::vector<StaleReason> out;
  if (recorded.target != current.target) out.push_back(StaleReason::target_changed);
  if (recorded.style_database != current.style_database) out.push_back(StaleReason::style_database);
  if (recorded.rotation_reference != current.rotation_reference) out.push_back(StaleReason::rotation_reference);
  if (recorded.settings != current.settings) out.push_back(StaleReason::settings);
  if (recorded.engine != current.engine)
    out.push_back(recorded.engine > current.engine ? StaleReason::engine_newer : StaleReason::engine);
  return out;
}

}  // namespace stylefill::enhance
