#include "stylefill/enhance/provenance.hpp"

#include <algorithm>
#include <cassert>
#include <ctime>
#include <map>
#include <set>

#include "stylefill/base/sha256.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::enhance {

namespace {
nlohmann::json clip_ref(const transfer::LibraryClip& c) {
  return {{"id", c.id}, {"name", c.name}, {"action", c.action}, {"style", c.style}, {"content_hash", c.hash}};
}

const char* role_of(bool styled) { return styled ? "source_style" : "reference_neutral"; }

// The document without `used`; `uses` is its summary (uses_summary).
nlohmann::json document_but_used(const ProvenanceInput& in, nlohmann::json uses);

}  // namespace

std::vector<ClipUse> clip_uses(const transfer::StyleDb& db, const transfer::ClipResult& result) {
  const std::vector<double>& share = result.usage.clip_share;
  assert(share.size() == db.clips().size());
  std::vector<ClipUse> out;
  for (std::size_t c = 0; c < share.size(); ++c)
    if (share[c] > 0)  // a sum of 1 may round above it
      out.push_back({static_cast<int>(c), db.clips()[c].style != db.neutral(), std::min(share[c], 1.0)});
  return out;
}

std::vector<std::size_t> listed_uses(std::span<const ClipUse> uses) {
  std::vector<std::size_t> order(uses.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return uses[a].share > uses[b].share; });
  double total = 0;
  for (const ClipUse& u : uses) total += u.share;
  std::vector<std::size_t> out;
  double listed = 0;
  for (std::size_t i : order) {
    if (out.size() >= kMaxListedUses || (listed >= kListedMass * total && uses[i].share < kMinListedShare)) break;
    out.push_back(i);
    listed += uses[i].share;
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string uses_digest(const transfer::StyleDb& db, std::span<const ClipUse> uses) {
  Sha256 h;
  h.update("stylefill-uses-v1\n");
  for (const ClipUse& u : uses) {  // the line's pieces, with no string made per clip
    h.update(db.clips()[u.clip].hash);
    h.update(u.styled ? " source_style " : " reference_neutral ");
    h.update(provenance_json_text(nlohmann::json(u.share)));
    h.update("\n");
  }
  return h.hex();
}

nlohmann::json use_json(const transfer::StyleDb& db, const ClipUse& use) {
  nlohmann::json u = clip_ref(db.clips()[use.clip]);
  u["role"] = role_of(use.styled);
  u["share"] = use.share;
  return u;
}

nlohmann::json uses_summary(const transfer::StyleDb& db, std::span<const ClipUse> uses, std::span<const std::size_t> listed) {
  assert(!uses.empty());  // a fill's clip shares sum to 1 per role
  double total = 0, in_list = 0;
  for (const ClipUse& u : uses) total += u.share;
  for (std::size_t i : listed) in_list += uses[i].share;
  // Per (action, role): the clips and their summed share.
  std::map<std::pair<std::string, bool>, std::pair<int, double>> groups;
  for (const ClipUse& u : uses) {
    auto& g = groups[{db.clips()[u.clip].action, u.styled}];
    ++g.first;
    g.second += u.share;
  }
  nlohmann::json by_action = nlohmann::json::array();
  for (const auto& [key, g] : groups)
    by_action.push_back({{"action", key.first},
                         {"style", key.second ? db.style() : db.neutral()},
                         {"role", role_of(key.second)},
                         {"clips", g.first},
                         {"share", g.second}});
  return {{"count", uses.size()},
          {"listed", listed.size()},
          {"listed_share", total > 0 ? std::min(in_list / total, 1.0) : 0.0},
          {"digest", uses_digest(db, uses)},
          {"by_action", std::move(by_action)}};
}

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
  const std::vector<ClipUse> uses = clip_uses(db, *in.result);
  const std::vector<std::size_t> listed = listed_uses(uses);
  nlohmann::json used = nlohmann::json::array();
  for (std::size_t i : listed) used.push_back(use_json(db, uses[i]));
  nlohmann::json doc = document_but_used(in, uses_summary(db, uses, listed));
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
  const std::vector<ClipUse> uses = clip_uses(*db, *in.result);
  const std::vector<std::size_t> listed = listed_uses(uses);
  std::string used = "[";
  for (std::size_t i : listed) {
    const ClipUse& u = uses[i];
    assert(u.styled == (head_[u.clip].find("\"source_style\"") != std::string::npos));
    if (used.size() > 1) used += ',';
    used += head_[u.clip];
    used += provenance_json_text(nlohmann::json(u.share));
    used += tail_[u.clip];
  }
  used += ']';
  // The object's keys in dump order, `used` at its place among them.
  const nlohmann::json doc = document_but_used(in, uses_summary(*db, uses, listed));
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

nlohmann::json document_but_used(const ProvenanceInput& in, nlohmann::json uses) {
  const auto& db = *in.db;
  const auto& m = in.result->metrics;
  nlohmann::json doc = {
      {"schema", "stylefill-provenance"},
      {"schema_version", kProvenanceVersion},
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
      {"uses", std::move(uses)},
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

namespace {

// Version 3's `uses`, checked against the `used` already read into `out`.
Status read_uses(const nlohmann::json& doc, ProvenanceLinks& out, const std::string& source) {
  auto bad = [&](const std::string& pointer, const std::string& what) {
    return make_error(ErrorCode::validation, "provenance " + pointer + ": " + what, source);
  };
  if (!doc.contains("uses") || !doc["uses"].is_object()) return bad("/uses", "missing or not an object");
  const nlohmann::json& u = doc["uses"];
  auto count_at = [&](const nlohmann::json& obj, const char* key, const std::string& pointer) -> Result<int> {
    if (!obj.contains(key) || !obj[key].is_number_integer() || obj[key].get<std::int64_t>() < 0 ||
        obj[key].get<std::int64_t>() > (1 << 30))
      return bad(pointer + "/" + key, "missing or not a count");
    return static_cast<int>(obj[key].get<std::int64_t>());
  };
  SF_ASSIGN(out.count, count_at(u, "count", "/uses"));
  SF_ASSIGN(const int listed, count_at(u, "listed", "/uses"));
  if (listed != static_cast<int>(out.used.size()))
    return bad("/uses/listed", std::to_string(listed) + " entries, but /used has " + std::to_string(out.used.size()));
  if (listed > static_cast<int>(kMaxListedUses)) return bad("/uses/listed", "more than " + std::to_string(kMaxListedUses));
  if (out.count < listed) return bad("/uses/count", "fewer clips than /used lists");
  auto fraction_at = [&](const nlohmann::json& obj, const char* key, const std::string& pointer) -> Result<double> {
    if (!obj.contains(key) || !obj[key].is_number()) return bad(pointer + "/" + key, "missing or not a number");
    const double x = obj[key].get<double>();
    if (!(x > 0 && x <= 1.000001)) return bad(pointer + "/" + key, "not in (0, 1]");
    return x;
  };
  SF_TRY(fraction_at(u, "listed_share", "/uses"));
  if (!u.contains("digest") || !u["digest"].is_string() || u["digest"].get<std::string>().size() != 64 ||
      u["digest"].get<std::string>().find_first_not_of("0123456789abcdef") != std::string::npos)
    return bad("/uses/digest", "missing or not a SHA-256 in hex");
  out.digest = u["digest"].get<std::string>();
  if (!u.contains("by_action") || !u["by_action"].is_array()) return bad("/uses/by_action", "missing or not an array");
  std::int64_t clips = 0;
  std::set<std::pair<std::string, std::string>> seen;  // (action, role)
  for (std::size_t k = 0; k < u["by_action"].size(); ++k) {
    const nlohmann::json& g = u["by_action"][k];
    const std::string at = "/uses/by_action/" + std::to_string(k);
    ProvenanceLinks::Group group;
    for (const std::pair<const char*, std::string*>& f :
         {std::pair{"action", &group.action}, {"style", &group.style}, {"role", &group.role}}) {
      if (!g.is_object() || !g.contains(f.first) || !g[f.first].is_string())
        return bad(at + "/" + f.first, "missing or not a string");
      *f.second = g[f.first].get<std::string>();
    }
    if (group.role != "source_style" && group.role != "reference_neutral")
      return bad(at + "/role", "not source_style or reference_neutral");
    if (!seen.insert({group.action, group.role}).second) return bad(at, "a second group of this action and role");
    SF_ASSIGN(group.clips, count_at(g, "clips", at));
    if (group.clips < 1) return bad(at + "/clips", "not 1 or more");
    SF_ASSIGN(group.share, fraction_at(g, "share", at));
    clips += group.clips;
    out.groups.push_back(std::move(group));
  }
  if (clips != out.count)
    return bad("/uses/by_action", "its clips add up to " + std::to_string(clips) + ", not /uses/count " + std::to_string(out.count));
  return {};
}

}  // namespace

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
  const auto version = doc["schema_version"].get<std::int64_t>();
  if (version < 1 || version > kProvenanceVersion)
    return bad("/schema_version", "version " + doc["schema_version"].dump() + " is not 1 to " +
                                      std::to_string(kProvenanceVersion) + " (written by a newer stylefill?)");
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
  out.count = static_cast<int>(out.used.size());
  if (version >= 3) SF_TRY(read_uses(doc, out, source));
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
