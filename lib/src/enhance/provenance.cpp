#include "stylefill/enhance/provenance.hpp"

#include <algorithm>
#include <cassert>
#include <ctime>

#include "stylefill/generated/version.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::enhance {

namespace {
nlohmann::json clip_ref(const transfer::LibraryClip& c) {
  return {{"id", c.id}, {"name", c.name}, {"action", c.action}, {"style", c.style}, {"content_hash", c.hash}};
}

// Each clip of the database once, with its share of the transfer: the summed shares of
// the pairs it is in (as the styled source or the neutral reference). Listing pairs would
// grow with takes² per action; clips grow with the takes. `styled` marks the sources.
void clip_shares(const ProvenanceInput& in, std::vector<double>& share, std::vector<char>& styled) {
  const auto& db = *in.db;
  share.assign(db.clips().size(), 0.0);
  styled.assign(db.clips().size(), 0);
  for (std::size_t k = 0; k < db.pairs().size(); ++k) {
    const double x = in.result->usage.pair_share[k];
    if (!(x > 0)) continue;
    share[db.pairs()[k].styled] += x;
    share[db.pairs()[k].neutral] += x;
    styled[db.pairs()[k].styled] = 1;
  }
}

const char* role_of(bool styled) { return styled ? "source_style" : "reference_neutral"; }

// The document without `used`.
nlohmann::json document_but_used(const ProvenanceInput& in);

}  // namespace

nlohmann::json quality_json(const transfer::ClipMetrics& m) {
  return {{"foot_skate_input", m.skate_input},
          {"foot_skate_raw", m.skate_raw},
          {"foot_skate_cleaned", m.skate_clean},
          {"foot_skate_unit", "skeleton heights per second"},
          {"contact_frames", m.contact_frames},
          {"legs", m.legs},
          {"legs_without_ik", m.legs_skipped},
          {"mean_abs_dof_change", m.mean_abs_dof_change},
          {"max_root_path_deviation", m.max_root_path_deviation},
          {"max_foot_lift", m.max_foot_lift}};
}

nlohmann::json provenance_document(const ProvenanceInput& in) {
  const auto& db = *in.db;
  std::vector<double> share;
  std::vector<char> styled;
  clip_shares(in, share, styled);
  nlohmann::json used = nlohmann::json::array();
  for (std::size_t c = 0; c < share.size(); ++c) {
    if (!(share[c] > 0)) continue;
    nlohmann::json u = clip_ref(db.clips()[c]);
    u["role"] = role_of(styled[c]);
    u["share"] = std::min(share[c], 1.0);  // a sum of shares of 1 may round above it
    used.push_back(std::move(u));
  }
  nlohmann::json doc = document_but_used(in);
  doc["used"] = std::move(used);
  return doc;
}

std::string provenance_json_text(const nlohmann::json& doc) {
  return doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string ProvenanceWriter::text(const ProvenanceInput& in, const std::shared_ptr<const transfer::StyleDb>& db) {
  assert(db.get() == in.db);
  if (db_.lock() != db) {
    // Each clip's entry as provenance_document makes it, cut at the share: keys in
    // nlohmann's (sorted) order action, content_hash, id, name, role, share, style.
    db_ = db;
    head_.clear();
    tail_.clear();
    std::vector<char> source(db->clips().size(), 0);
    for (const auto& p : db->pairs()) source[p.styled] = 1;
    for (std::size_t c = 0; c < db->clips().size(); ++c) {
      const transfer::LibraryClip& clip = db->clips()[c];
      using J = nlohmann::json;
      head_.push_back("{\"action\":" + provenance_json_text(J(clip.action)) +
                      ",\"content_hash\":" + provenance_json_text(J(clip.hash)) + ",\"id\":" + provenance_json_text(J(clip.id)) +
                      ",\"name\":" + provenance_json_text(J(clip.name)) + ",\"role\":" +
                      provenance_json_text(J(role_of(source[c]))) + ",\"share\":");
      tail_.push_back(",\"style\":" + provenance_json_text(J(clip.style)) + "}");
    }
  }
  std::vector<double> share;
  std::vector<char> styled;
  clip_shares(in, share, styled);
  std::string used = "[";
  for (std::size_t c = 0; c < share.size(); ++c) {
    if (!(share[c] > 0)) continue;
    assert(styled[c] == (head_[c].find("\"source_style\"") != std::string::npos));
    if (used.size() > 1) used += ',';
    used += head_[c];
    used += provenance_json_text(nlohmann::json(std::min(share[c], 1.0)));
    used += tail_[c];
  }
  used += ']';
  // The object's keys in dump order, `used` at its place among them.
  const nlohmann::json doc = document_but_used(in);
  std::string out = "{";
  bool placed = false;
  auto key = [&](const std::string& k) {
    if (out.size() > 1) out += ',';
    out += provenance_json_text(nlohmann::json(k));
    out += ':';
  };
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (!placed && it.key() > std::string("used")) {
      key("used");
      out += used;
      placed = true;
    }
    key(it.key());
    out += provenance_json_text(it.value());
  }
  if (!placed) {
    key("used");
    out += used;
  }
  out += '}';
  return out;
}

namespace {

nlohmann::json document_but_used(const ProvenanceInput& in) {
  const auto& db = *in.db;
  const auto& m = in.result->metrics;
  nlohmann::json doc = {
      {"schema", "stylefill-provenance"},
      {"schema_version", 2},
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
        {"rotation_reference", "mean local rotation of the skeleton's captured neutral clips"},
        {"style_database",
         {{"style", db.style()}, {"actions", db.actions()}, {"pairs", db.pairs().size()}}}}},
      {"wasDerivedFrom", clip_ref(*in.target)},
      {"corpus", {{"captured_digest", in.corpus_digest}, {"captured_clips", in.captured_clips}}},
      {"inputs", inputs_json(in.inputs)},
      {"quality", quality_json(m)},
      {"volatile", {{"job_id", in.job_id}, {"created_at", in.created_at}}},
  };
  if (!in.replaces.is_null()) doc["volatile"]["replaces"] = in.replaces;
  // Where a segmented transfer cut the target: the first frame of every segment.
  if (in.settings->method == transfer::Method::segmented)
    doc["wasGeneratedBy"]["segment_starts"] = in.result->usage.segment_starts;
  return doc;
}

}  // namespace

nlohmann::json stable_part(const nlohmann::json& provenance) {
  nlohmann::json j = provenance;
  j.erase("volatile");
  return j;
}

std::int64_t ProvenanceLinks::main_source() const {
  std::int64_t best = 0;
  double share = -1;
  for (const auto& u : used)
    if (u.role == "source_style" && u.share > share) {
      best = u.id;
      share = u.share;
    }
  return best;
}

Result<ProvenanceLinks> read_provenance_links(const nlohmann::json& doc, const std::string& source) {
  using json = nlohmann::json;
  auto bad = [&](const std::string& pointer, const std::string& what) {
    return make_error(ErrorCode::validation, "provenance " + pointer + ": " + what, source);
  };
  if (!doc.is_object()) return bad("/", "not a JSON object");
  if (!doc.contains("schema") || doc["schema"] != "stylefill-provenance")
    return bad("/schema", "not \"stylefill-provenance\"");
  if (!doc.contains("schema_version") || !doc["schema_version"].is_number_integer())
    return bad("/schema_version", "missing or not an integer");
  if (const auto v = doc["schema_version"].get<std::int64_t>(); v != 1 && v != 2)
    return bad("/schema_version", "version " + doc["schema_version"].dump() + " is not 1 or 2 (written by a newer stylefill?)");
  auto id_at = [&](const json& obj, const std::string& pointer) -> Result<std::int64_t> {
    if (!obj.is_object() || !obj.contains("id") || !obj["id"].is_number_integer())
      return bad(pointer + "/id", "missing or not an integer");
    const auto id = obj["id"].get<std::int64_t>();
    if (id <= 0) return bad(pointer + "/id", "not a clip id (must be positive)");
    return id;
  };
  ProvenanceLinks out;
  if (!doc.contains("wasDerivedFrom")) return bad("/wasDerivedFrom", "missing");
  SF_ASSIGN(out.derived_from, id_at(doc["wasDerivedFrom"], "/wasDerivedFrom"));
  if (!doc.contains("used") || !doc["used"].is_array()) return bad("/used", "missing or not an array");
  for (std::size_t k = 0; k < doc["used"].size(); ++k) {
    const json& u = doc["used"][k];
    const std::string at = "/used/" + std::to_string(k);
    ProvenanceLinks::Use use;
    SF_ASSIGN(use.id, id_at(u, at));
    if (!u.contains("role") || !u["role"].is_string()) return bad(at + "/role", "missing or not a string");
    use.role = u["role"].get<std::string>();
    if (!u.contains("share") || !u["share"].is_number()) return bad(at + "/share", "missing or not a number");
    use.share = u["share"].get<double>();
    if (!(use.share >= 0 && use.share <= 1)) return bad(at + "/share", "not between 0 and 1");
    out.used.push_back(std::move(use));
  }
  return out;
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
