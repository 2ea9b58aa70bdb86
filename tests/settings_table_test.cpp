// The one declaration of the transfer settings (transfer::setting_table()) against
// everything that reads or describes them: the config parser, to_json, the checked-in
// JSON Schema (and python3-jsonschema's verdicts on it), the eval modifiers, the fuzz
// dictionary and the style database's settings check.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include "stylefill/eval/loo.hpp"
#include "stylefill/transfer/settings_json.hpp"
#include "stylefill/transfer/style_db.hpp"
#include "cli_support.hpp"
#include "support.hpp"
#include "transfer_support.hpp"

using namespace stylefill;
using namespace stylefill::transfer;
using nlohmann::json;

namespace {

// A config that sets one key.
json config_of(const SettingSpec& spec, const json& value) {
  json j = json::object();
  j[setting_pointer(spec)] = value;
  return j;
}

// to_json without one key: what must not move when only that key is set.
json without(json j, const SettingSpec& spec) {
  const json::json_pointer p = setting_pointer(spec);
  j[p.parent_pointer()].erase(p.back());
  return j;
}

struct Case {
  json value;
  bool valid;
};

// Values at and just past the setting's bounds, and of the wrong type.
std::vector<Case> cases_of(const SettingSpec& spec) {
  const double inf = std::numeric_limits<double>::infinity();
  const double below = std::nextafter(spec.lo, -inf), above = std::nextafter(spec.hi, inf);
  const int lo = static_cast<int>(spec.lo), hi = static_cast<int>(spec.hi);
  switch (spec.type) {
    case SettingType::number:
      return {{spec.lo, true}, {spec.hi, true}, {below, false}, {above, false}, {"1", false}, {true, false}};
    case SettingType::integer:
      return {{lo, true}, {hi, true}, {static_cast<double>(hi), true}, {lo - 1, false}, {hi + 1, false},
              {lo + 0.5, false}, {"1", false}};
    case SettingType::boolean: return {{true, true}, {false, true}, {1, false}, {"true", false}};
    case SettingType::choice: {
      std::vector<Case> out = {{"no-such-choice", false}, {0, false}};
      for (std::string_view c : spec.choices) out.push_back({std::string(c), true});
      return out;
    }
    case SettingType::numbers:
      return {{json::array({spec.lo, spec.hi}), true},
              {json(std::vector<double>(spec.max_items, spec.hi)), true},
              {json(std::vector<double>(spec.max_items + 1, spec.hi)), false},
              {json::array(), false},
              {json::array({above}), false},
              {spec.lo, false}};
    case SettingType::names:
      return {{json::array({"A", "B"}), true}, {json::array(), true}, {json::array({1}), false}, {"A", false}};
  }
  return {};
}

// A valid value other than `current` (a to_json value).
json other_value(const SettingSpec& spec, const json& current) {
  for (const Case& c : cases_of(spec)) {
    if (!c.valid) continue;
    auto parsed = settings_from_json(config_of(spec, c.value), "t.json");
    REQUIRE(parsed.ok());
    if (to_json(*parsed)[setting_pointer(spec)] != current) return c.value;
  }
  FAIL("no other value for " << spec.key);
  return {};
}

// The names of the documents python3-jsonschema refuses (validate-json.py's stderr).
std::set<std::string> schema_refuses(const std::vector<std::string>& docs, const test::TempDir& tmp) {
  std::string cmd = "/usr/bin/python3 " + test::shell_quote(STYLEFILL_SOURCE_DIR "/scripts/validate-json.py") + " " +
                    test::shell_quote(STYLEFILL_SOURCE_DIR "/schemas/transfer-config.schema.json");
  for (const std::string& d : docs) cmd += " " + test::shell_quote(d);
  const fs::path log = tmp.path / "validate.log", out = tmp.path / "validate.out";
  const int rc = std::system((cmd + " > " + test::shell_quote(out.string()) + " 2> " + test::shell_quote(log.string())).c_str());
  REQUIRE(WIFEXITED(rc));
  REQUIRE_MESSAGE(test::slurp(out).find("validated " + std::to_string(docs.size()) + " documents") != std::string::npos,
                  test::slurp(log));
  std::set<std::string> refused;
  std::istringstream lines(test::slurp(log));
  for (std::string line; std::getline(lines, line);) refused.insert(line.substr(0, line.find(": ")));
  return refused;
}

}  // namespace

TEST_CASE("settings table: schemas/transfer-config.schema.json is the table's schema, byte for byte") {
  const std::string path = STYLEFILL_SOURCE_DIR "/schemas/transfer-config.schema.json";
  const std::string want = config_schema().dump(2) + "\n";
  if (std::getenv("STYLEFILL_UPDATE_SCHEMAS")) std::ofstream(path, std::ios::binary) << want;
  CHECK_MESSAGE(test::slurp(path) == want,
                "the schema differs from transfer::setting_table(); regenerate it with "
                "STYLEFILL_UPDATE_SCHEMAS=1 ctest -R 'settings table'");
}

TEST_CASE("settings table: every key's bounds and types get the same verdict from the loader and the schema, and an accepted value is what to_json reports") {
  test::TempDir tmp("settings-table");
  const json defaults = to_json({});
  std::vector<std::string> docs;
  std::vector<std::pair<const SettingSpec*, Case>> all;
  for (const SettingSpec& spec : setting_table()) {
    CAPTURE(spec.key);
    REQUIRE(defaults.contains(setting_pointer(spec)));
    for (const Case& c : cases_of(spec)) {
      docs.push_back((tmp.path / ("case-" + std::to_string(docs.size()) + ".json")).string());
      std::ofstream(docs.back()) << config_of(spec, c.value).dump();
      all.push_back({&spec, c});
    }
  }
  const std::set<std::string> refused = schema_refuses(docs, tmp);
  int valid = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const auto& [spec, c] = all[i];
    CAPTURE(spec->key);
    CAPTURE(c.value.dump());
    const auto parsed = settings_from_file(docs[i]);
    CHECK(parsed.ok() == c.valid);
    CHECK_MESSAGE(!refused.count(docs[i]) == c.valid, "python3-jsonschema disagrees");
    if (!parsed.ok()) {
      CHECK_MESSAGE(parsed.error().message.find("config key '" + std::string(spec->key) + "'") != std::string::npos,
                    parsed.error().message);
      continue;
    }
    ++valid;
    const json out = to_json(*parsed);
    CHECK(out[setting_pointer(*spec)] == c.value);
    CHECK(without(out, *spec) == without(defaults, *spec));
  }
  CHECK(valid > 0);
  CHECK(valid < static_cast<int>(all.size()));
  // Keys the table does not have are refused by both.
  for (const char* bad : {R"({"no_such_key": 1})", R"({"feet": {"no_such_key": 1}})", R"({"feet": 1})",
                          R"({"feet.soft_reach": 0.1})", R"({"segments.threshold": 0.5})"}) {
    CAPTURE(bad);
    const auto r = settings_from_json(json::parse(bad), "t.json");
    REQUIRE(!r.ok());
    CHECK(r.error().message.find("config key '") != std::string::npos);
  }
  // A stranger is named before any bad value, and two bad values always name the table's first.
  CHECK(settings_from_json(json::parse(R"({"method": "x", "zz": 1})"), "t.json").error().message.find("'zz'") !=
        std::string::npos);
  CHECK(settings_from_json(json::parse(R"({"up_axis": 7, "method": "x"})"), "t.json").error().message.find("'method'") !=
        std::string::npos);
}

TEST_CASE("settings table: each eval alias sets its key exactly as the config does") {
  // The modifiers' meanings, written out: a table edit that moves one fails here.
  const std::map<std::string, std::string> meaning = {
      {"dc", "dc_policy"},         {"sall", "s_over_ac"},
      {"win", "window_seconds"},   {"k", "k_neighbours"},
      {"ds", "delta_smoothing_seconds"}, {"pair", "pairing"},
      {"wsel", "window_selection"}, {"wbw", "window_blend_width"},
      {"sel", "selection"},        {"bw", "blend_width"},
      {"ac", "ac_policy"},         {"rp", "ratio_prior"},
      {"phase", "phase_term"},     {"segth", "segments.threshold"},
      {"segmin", "segments.min_seconds"}, {"segpose", "segments.use_speed"},
      {"segfix", "segments.fixed_seconds"}, {"segx", "segment_crossfade_seconds"},
      {"nofoot", "foot_cleanup"},  {"bf", "feet.blend_frames"},
      {"sr", "feet.soft_reach"},   {"nolift", "feet.lift_out_of_reach"}};
  std::set<std::string> listed;  // method_modifiers(), split
  {
    std::string all = eval::method_modifiers();
    for (std::size_t at = 0, comma; at < all.size(); at = comma + 2) {
      comma = all.find(", ", at);
      if (comma == std::string::npos) comma = all.size();
      std::string m = all.substr(at, comma - at);
      if (!m.empty() && m.back() == '=') m.pop_back();
      listed.insert(m);
    }
  }
  std::set<std::string> aliases;
  for (const SettingSpec& spec : setting_table()) {
    if (spec.alias.empty()) continue;
    CAPTURE(spec.key);
    CHECK(aliases.insert(std::string(spec.alias)).second);
    CHECK(listed.count(std::string(spec.alias)));
    CHECK_MESSAGE(meaning.count(std::string(spec.alias)), spec.alias << " has no written meaning here");
    if (meaning.count(std::string(spec.alias))) CHECK(meaning.at(std::string(spec.alias)) == spec.key);
    std::vector<std::pair<std::string, json>> uses;  // modifier text, the config value it means
    switch (spec.type) {
      case SettingType::boolean: uses = {{std::string(spec.alias), false}}; break;
      case SettingType::number: uses = {{std::string(spec.alias) + "=" + json(spec.hi).dump(), spec.hi}}; break;
      case SettingType::integer:
        uses = {{std::string(spec.alias) + "=" + std::to_string(static_cast<int>(spec.hi)), static_cast<int>(spec.hi)}};
        break;
      case SettingType::choice:
        for (std::string_view c : spec.choices) uses.push_back({std::string(spec.alias) + "=" + std::string(c), std::string(c)});
        break;
      case SettingType::numbers:
        uses = {{std::string(spec.alias) + "=" + json(spec.lo).dump() + "/" + json(spec.hi).dump(), json::array({spec.lo, spec.hi})}};
        if (!spec.preset.empty()) uses.push_back({std::string(spec.alias) + "=" + std::string(spec.preset), spec.preset_value()});
        break;
      case SettingType::names: FAIL("a list of names has no eval alias"); break;
    }
    for (const auto& [text, value] : uses) {
      CAPTURE(text);
      const auto m = eval::parse_method_spec("core+" + text);
      REQUIRE_MESSAGE(m.ok(), m.error().to_string());
      const auto want = settings_from_json(config_of(spec, value), "t.json");
      REQUIRE(want.ok());
      CHECK(to_json(m->settings) == to_json(*want));
    }
  }
  CHECK(aliases.size() == meaning.size());
  CHECK(listed == aliases);
  CHECK(!eval::parse_method_spec("core+nofoot=1").ok());  // a flag takes no value
  CHECK(!eval::parse_method_spec("core+bw").ok());        // a number needs one
  CHECK(!eval::parse_method_spec("core+no_such_alias=1").ok());
}

TEST_CASE("settings table: the fuzz dictionary has every key and every spelling") {
  const std::string dict = test::slurp(STYLEFILL_SOURCE_DIR "/tests/fuzz/config.dict");
  std::set<std::string> words;
  std::istringstream lines(dict);
  for (std::string line; std::getline(lines, line);) words.insert(line);
  auto quoted = [](std::string_view w) { return "\"\\\"" + std::string(w) + "\\\"\""; };
  for (const SettingSpec& spec : setting_table()) {
    CAPTURE(spec.key);
    std::string_view rest = spec.key;
    for (std::size_t dot; (dot = rest.find('.')) != std::string_view::npos; rest = rest.substr(dot + 1))
      CHECK_MESSAGE(words.count(quoted(rest.substr(0, dot))), quoted(rest.substr(0, dot)));
    CHECK_MESSAGE(words.count(quoted(rest)), quoted(rest));
    for (std::string_view c : spec.choices) CHECK_MESSAGE(words.count(quoted(c)), quoted(c));
  }
}

TEST_CASE("settings table: each spelling names the enum value it means") {
  auto read = [](const char* text) {
    auto s = settings_from_json(json::parse(text), "t.json");
    REQUIRE(s.ok());
    return *s;
  };
  CHECK(read(R"({"method": "core"})").method == Method::core);
  CHECK(read(R"({"method": "windowed"})").method == Method::windowed);
  CHECK(read(R"({"method": "generalized"})").method == Method::generalized);
  CHECK(read(R"({"method": "segmented"})").method == Method::segmented);
  CHECK(read(R"({"dc_policy": "signed_mean"})").dc == DcPolicy::signed_mean);
  CHECK(read(R"({"dc_policy": "magnitude"})").dc == DcPolicy::magnitude);
  CHECK(read(R"({"dc_policy": "keep"})").dc == DcPolicy::keep);
  CHECK(read(R"({"pairing": "dtw"})").pairing == Pairing::dtw);
  CHECK(read(R"({"pairing": "nearest"})").pairing == Pairing::nearest);
  CHECK(read(R"({"window_selection": "nearest"})").window_selection == WindowSelection::nearest);
  CHECK(read(R"({"window_selection": "blend"})").window_selection == WindowSelection::blend);
  CHECK(read(R"({"selection": "power"})").selection == SourceSelection::power);
  CHECK(read(R"({"selection": "blend"})").selection == SourceSelection::blend);
  CHECK(read(R"({"ac_policy": "eq5"})").ac == AcPolicy::eq5);
  CHECK(read(R"({"ac_policy": "eq5_then_ratio"})").ac == AcPolicy::eq5_then_ratio);
  CHECK(read(R"({"ac_policy": "ratio"})").ac == AcPolicy::ratio);
  CHECK(read(R"({"phase_term": "style_change"})").phase_term == PhaseTerm::style_change);
  CHECK(read(R"({"phase_term": "paper"})").phase_term == PhaseTerm::paper);
  CHECK(to_string(Method::segmented) == "segmented");
  CHECK(to_string(AcPolicy::eq5_then_ratio) == "eq5_then_ratio");
  const TransferSettings axis = read(R"({"up_axis": 2})");
  CHECK(axis.motion.up_axis == 2);
  CHECK(axis.feet.up_axis == 2);  // one key, both readers
  CHECK(parse_method("segmented").ok());
  CHECK(parse_method("no-such-method").error().message.find("core, windowed, generalized or segmented") != std::string::npos);
}

TEST_CASE("settings table: a style database refuses a job that differs from it in a database setting, and serves one that differs in any other") {
  const Animation walk = action("walk"), proud = styled(walk, "proud");
  spectral::FftPlans plans;
  TransferSettings built;
  built.method = Method::generalized;  // every database setting is read: windows, phases, pairing
  auto db = StyleDb::build({lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", proud)}, "neutral", "proud", built, plans);
  REQUIRE_MESSAGE(db.ok(), db.error().to_string());
  const json base = to_json((*db)->built_with());
  int database = 0;
  for (const SettingSpec& spec : setting_table()) {
    if (spec.key == "method") continue;  // a method that needs less than the database has is served (transfer_test)
    CAPTURE(spec.key);
    const auto job = settings_from_json(config_of(spec, other_value(spec, base[setting_pointer(spec)])), "t.json",
                                        (*db)->built_with());
    REQUIRE(job.ok());
    const Status s = (*db)->check_settings(*job);
    CHECK_MESSAGE(s.ok() != spec.database, (s.ok() ? std::string("served") : s.error().message));
    database += spec.database;
  }
  CHECK(database == 3);  // window_seconds, pairing, power_include_dc
  TransferSettings core = (*db)->built_with();
  core.method = Method::core;
  CHECK(find_setting("method")->database);
  CHECK((*db)->check_settings(core).ok());
}
