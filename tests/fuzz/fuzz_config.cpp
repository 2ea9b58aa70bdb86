// Fuzz target: the JSON loaders. The input is parsed once (nlohmann, no exceptions)
// and every loader in kLoaders gets the document: the transfer config (--config) and
// the provenance link reader and its `inputs` reader, so the corpus and the regression
// files serve them all.
// Properties of the config loader: an accepted config is reflected exactly (every key
// given has that value in to_json of the result, so nothing is silently clamped or
// wrapped), and to_json of the result loads again to the same settings.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "fuzz_check.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/enhance/staleness.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace {

using nlohmann::json;
using namespace stylefill;

// `given` as a loader should have stored it: numbers equal as doubles (3 and 3.0
// are the same setting), arrays element by element, objects key by key (`stored`
// may have more keys: the defaults).
bool reflects(const json& given, const json& stored) {
  if (given.is_number()) return stored.is_number() && given.get<double>() == stored.get<double>();
  if (given.is_array()) {
    if (!stored.is_array() || stored.size() != given.size()) return false;
    for (std::size_t i = 0; i < given.size(); ++i)
      if (!reflects(given[i], stored[i])) return false;
    return true;
  }
  if (given.is_object()) {
    if (!stored.is_object()) return false;
    for (const auto& [key, value] : given.items())
      if (!stored.contains(key) || !reflects(value, stored[key])) return false;
    return true;
  }
  return given == stored;
}

void transfer_settings(const json& j) {
  auto s = transfer::settings_from_json(j, "fuzz.json");
  if (!s.ok()) {
    FUZZ_CHECK(s.error().file == "fuzz.json" && !s.error().message.empty());
    return;
  }
  const json stored = transfer::to_json(*s);
  for (const auto& [key, value] : j.items())
    if (key != "$schema") FUZZ_CHECK_MSG(reflects(value, stored.at(key)), key + ": " + value.dump() + " stored as " + stored.at(key).dump());
  auto again = transfer::settings_from_json(stored, "stored.json");
  FUZZ_CHECK_MSG(again.ok(), again.ok() ? std::string() : again.error().to_string());
  FUZZ_CHECK_MSG(transfer::to_json(*again) == stored, stored.dump());
}

// Properties of the provenance link reader (what the report follows): accepted links
// are positive ids with shares in [0, 1], main_source is 0 or a used source_style clip,
// and a refusal names the source and a JSON pointer.
void provenance_links(const json& j) {
  auto links = enhance::read_provenance_links(j, "fuzz: clip 1");
  if (!links.ok()) {
    FUZZ_CHECK(links.error().file == "fuzz: clip 1");
    FUZZ_CHECK_MSG(links.error().message.rfind("provenance /", 0) == 0, links.error().message);
    return;
  }
  FUZZ_CHECK(links->derived_from > 0);
  bool main_found = links->main_source() == 0;
  for (const auto& u : links->used) {
    FUZZ_CHECK(u.id > 0 && u.share >= 0 && u.share <= 1);
    if (u.id == links->main_source() && u.role == "source_style") main_found = true;
  }
  FUZZ_CHECK(main_found);
  // Version 3's summary agrees with `used`: at least as many clips as listed, and its
  // groups hold them all; earlier versions list every clip.
  FUZZ_CHECK(links->count >= static_cast<int>(links->used.size()));
  const bool v3 = j.at("schema_version") == 3;
  FUZZ_CHECK(v3 == !links->digest.empty());
  if (!v3) {
    FUZZ_CHECK(links->complete() && links->groups.empty());
  } else {
    FUZZ_CHECK(links->digest.size() == 64 && links->used.size() <= enhance::kMaxListedUses);
    int clips = 0;
    for (const auto& g : links->groups) clips += g.clips;
    FUZZ_CHECK(clips == links->count);
  }
}

// Properties of provenance's `inputs` reader (what staleness is judged by): accepted
// digests and engine are reflected exactly by inputs_json; a refusal names the source
// and /inputs.
void provenance_inputs(const json& j) {
  if (!j.is_object() || !j.contains("inputs")) return;
  auto in = enhance::parse_inputs(j["inputs"].dump(), "fuzz: clip 1");
  if (!in.ok()) {
    FUZZ_CHECK(in.error().file == "fuzz: clip 1");
    FUZZ_CHECK_MSG(in.error().message.rfind("provenance /inputs", 0) == 0, in.error().message);
    return;
  }
  const json back = enhance::inputs_json(*in);
  for (const auto& [key, value] : back.items())
    FUZZ_CHECK_MSG(j.at("inputs").at(key) == value, key + ": " + j.at("inputs").at(key).dump());
  auto again = enhance::parse_inputs(back.dump(), "stored");
  FUZZ_CHECK(again.ok() && *again == *in);
}

// Each loader checks its own properties on any JSON document.
using Loader = void (*)(const json&);
const Loader kLoaders[] = {
    transfer_settings,  // --config
    provenance_links,   // provenance documents read back from a corpus (report, npz export, --explain)
    provenance_inputs,  // their `inputs` (plan's staleness)
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;
  for (const Loader loader : kLoaders) loader(j);
  return 0;
}
