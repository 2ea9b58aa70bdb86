#include "stylefill/enhance/explain.hpp"

#include "stylefill/enhance/plan.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/enhance/run.hpp"
#include "stylefill/enhance/staleness.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::enhance {

namespace {

// A `used` entry without its id, for comparing documents across import histories.
nlohmann::json without_id(nlohmann::json entries) {
  for (auto& e : entries) e.erase("id");
  return entries;
}

// The settings the document records, checked against its settings digest (which
// also covers the motion settings its JSON leaves out).
Result<transfer::TransferSettings> recorded_settings(const nlohmann::json& doc, const std::string& source) {
  const nlohmann::json* params = nullptr;
  if (doc.contains("wasGeneratedBy") && doc["wasGeneratedBy"].is_object() && doc["wasGeneratedBy"].contains("parameters"))
    params = &doc["wasGeneratedBy"]["parameters"];
  if (!params || !params->is_object())
    return make_error(ErrorCode::validation, "provenance /wasGeneratedBy/parameters: missing or not an object", source);
  auto parsed = transfer::settings_from_json(*params, source);
  if (!parsed.ok()) {
    Error e = parsed.take_error();
    e.message = "provenance /wasGeneratedBy/parameters: " + e.message;
    return e;
  }
  transfer::TransferSettings s = std::move(parsed).value();
  if (doc.contains("inputs")) {
    SF_ASSIGN(const FillInputs in, parse_inputs(doc["inputs"].dump(), source));
    if (in.settings != settings_digest(s))
      return make_error(ErrorCode::validation,
                        "provenance /inputs/settings: the recorded parameters do not give the recorded settings digest "
                        "(the document is damaged, or the clip was made with motion settings this command cannot read)",
                        source);
  }
  return s;
}

}  // namespace

Result<Explanation> explain_clip(corpus::Corpus& corpus, std::int64_t id, int threads) {
  SF_ASSIGN(const corpus::ClipRecord rec, corpus.clip(id));
  const std::string source = corpus.path() + ": clip " + std::to_string(id);
  if (rec.origin != corpus::Origin::generated)
    return make_error(ErrorCode::usage, "clip " + std::to_string(id) + " (" + rec.name + ") is captured: only a generated clip has weights to explain", corpus.path());
  SF_ASSIGN(const std::optional<nlohmann::json> doc, corpus.provenance(id));
  if (!doc) return make_error(ErrorCode::validation, "clip " + std::to_string(id) + " has no provenance", corpus.path());
  SF_ASSIGN(const ProvenanceLinks links, read_provenance_links(*doc, source));
  // The neutral clip it names must be its take's (as the plan matches a fill to its
  // target); one gone was replaced or removed, which makes the fill stale.
  auto target = corpus.clip(links.derived_from);
  if (!target.ok() && target.error().code == ErrorCode::not_found)
    return make_error(ErrorCode::conflict,
                      "clip " + std::to_string(id) + " (" + rec.name + ") is stale: the neutral clip " +
                          std::to_string(links.derived_from) +
                          " it was made from is gone (replaced or removed); enhance --refresh makes it again",
                      corpus.path());
  if (!target.ok()) return target.take_error();
  if (target->origin != corpus::Origin::captured || target->action != rec.action ||
      generated_take(target->take) != rec.take)
    return make_error(ErrorCode::validation,
                      "provenance /wasDerivedFrom/id: clip " + std::to_string(links.derived_from) +
                          " is not the captured clip of " + rec.action + " whose take makes take " + rec.take,
                      source);
  EnhanceOptions o;
  SF_ASSIGN(o.settings, recorded_settings(*doc, source));
  o.filter.styles = {rec.style};
  o.filter.actions = {rec.action};
  o.filter.regenerate = true;
  o.threads = threads;
  o.dry_run = true;
  o.explain_clip = id;
  o.explain_target = links.derived_from;
  SF_ASSIGN(EnhanceReport report, run_enhance(corpus, o));
  Recomputed& r = *report.explained;
  Explanation e;
  e.clip = id;
  e.name = rec.name;
  e.derived_from = links.derived_from;
  e.version = (*doc)["schema_version"].get<int>();
  e.stored_listed = static_cast<int>(links.used.size());
  e.hash_matches = r.content_hash == rec.hash;
  // What the document would list: every clip for versions 1 and 2 (no digest), else
  // the listing rule's entries.
  const bool v3 = !links.digest.empty();
  e.digest_matches = !v3 || r.uses["digest"] == links.digest;
  e.listed_matches = without_id(v3 ? r.listed : r.used) == without_id((*doc)["used"]);
  e.used = std::move(r.used);
  e.uses = std::move(r.uses);
  return e;
}

}  // namespace stylefill::enhance
