#include "stylefill/enhance/provenance.hpp"

#include <ctime>

#include "stylefill/generated/version.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::enhance {

namespace {
nlohmann::json clip_ref(const transfer::LibraryClip& c) {
  return {{"id", c.id}, {"name", c.name}, {"action", c.action}, {"style", c.style}, {"content_hash", c.hash}};
}
}  // namespace

nlohmann::json provenance_document(const ProvenanceInput& in) {
  const auto& db = *in.db;
  nlohmann::json used = nlohmann::json::array();
  for (std::size_t k = 0; k < db.pairs().size(); ++k) {
    const double share = in.result->usage.pair_share[k];
    if (!(share > 0)) continue;
    const auto& p = db.pairs()[k];
    nlohmann::json src = clip_ref(db.clips()[p.styled]);
    src["role"] = "source_style";
    src["share"] = share;
    nlohmann::json ref = clip_ref(db.clips()[p.neutral]);
    ref["role"] = "reference_neutral";
    ref["share"] = share;
    used.push_back(std::move(src));
    used.push_back(std::move(ref));
  }
  const auto& m = in.result->metrics;
  return {
      {"schema", "stylefill-provenance"},
      {"schema_version", 1},
      {"entity",
       {{"name", in.name},
        {"action", in.action},
        {"style", in.style},
        {"take", in.take},
        {"content_hash", in.content_hash},
        {"frames", in.frames},
        {"fps", in.fps}}},
      {"wasGeneratedBy",
       {{"tool", {{"name", kToolName}, {"version", kVersion}, {"git_commit", kGitCommit}}},
        {"method", transfer::to_string(in.settings->method)},
        {"parameters", transfer::to_json(*in.settings)},
        {"rotation_reference", "mean local rotation of the skeleton's captured clips"},
        {"style_database",
         {{"style", db.style()}, {"actions", db.actions()}, {"pairs", db.pairs().size()}}}}},
      {"wasDerivedFrom", clip_ref(*in.target)},
      {"used", used},
      {"corpus", {{"captured_digest", in.corpus_digest}, {"captured_clips", in.captured_clips}}},
      {"quality",
       {{"foot_skate_input", m.skate_input},
        {"foot_skate_raw", m.skate_raw},
        {"foot_skate_cleaned", m.skate_clean},
        {"foot_skate_unit", "skeleton heights per second"},
        {"contact_frames", m.contact_frames},
        {"legs", m.legs},
        {"legs_without_ik", m.legs_skipped},
        {"mean_abs_dof_change", m.mean_abs_dof_change},
        {"max_root_path_deviation", m.max_root_path_deviation}}},
      {"volatile", {{"job_id", in.job_id}, {"created_at", in.created_at}}},
  };
}

nlohmann::json stable_part(const nlohmann::json& provenance) {
  nlohmann::json j = provenance;
  j.erase("volatile");
  return j;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace stylefill::enhance
