#include "jobs.hpp"

#include <sqlite3.h>

#include "stylefill/enhance/provenance.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::enhance {

nlohmann::json job_config(const EnhanceOptions& o) {
  nlohmann::json config = {{"settings", transfer::to_json(o.settings)},
                           {"styles", o.filter.styles},
                           {"actions", o.filter.actions},
                           {"regenerate", o.filter.regenerate},
                           {"refresh", o.filter.refresh},
                           {"max_clips_per_cell", o.filter.max_clips_per_cell},
                           {"threads", o.threads}};
  if (!o.job_config_extra.empty()) config["extra"] = nlohmann::json::parse(o.job_config_extra, nullptr, false);
  return config;
}

Result<std::int64_t> start_job(corpus::Corpus& corpus, const nlohmann::json& config) {
  auto& db = corpus.database();
  SF_ASSIGN(auto st, db.prepare("INSERT INTO jobs (kind, config, tool_version, started_at, status) "
                                "VALUES ('enhance', ?1, ?2, ?3, 'running')"));
  SF_TRY(st.bind_all(config.dump(), std::string(kVersion) + " (" + kGitCommit + ")", utc_now()));
  SF_TRY(st.run());
  return db.last_insert_rowid();
}

Status close_stale_jobs(corpus::Corpus& corpus) {
  SF_ASSIGN(auto st, corpus.database().prepare(
                         "UPDATE jobs SET status = 'interrupted', finished_at = ?1 WHERE status = 'running'"));
  SF_TRY(st.bind_all(utc_now()));
  return st.run();
}

Status finish_job(corpus::Corpus& corpus, std::int64_t job, const std::string& status, const EnhanceReport& r) {
  const nlohmann::json counts = {{"cells_planned", r.cells_planned},     {"cells_unfillable", r.cells_unfillable},
                                 {"cells_filled", r.cells_filled},       {"clips_written", r.clips_written},
                                 {"clips_resumed", r.clips_resumed},     {"clips_replaced", r.clips_replaced},
                                 {"clips_refreshed", r.clips_refreshed}, {"clips_removed", r.clips_removed},
                                 {"frames_written", r.frames_written},   {"seconds", r.seconds}};
  SF_ASSIGN(auto st, corpus.database().prepare("UPDATE jobs SET status = ?1, finished_at = ?2, counts = ?3 WHERE id = ?4"));
  SF_TRY(st.bind_all(status, utc_now(), counts.dump(), job));
  return st.run();
}

std::vector<std::pair<std::string, std::string>> replaced_cells(const Plan& plan) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const PlanCell& c : plan.cells)
    if (c.replaces_generated && c.unfillable.empty()) out.emplace_back(c.action, c.style);
  return out;
}

Result<int> delete_generated(corpus::Corpus& corpus, const std::vector<std::pair<std::string, std::string>>& cells) {
  auto& db = corpus.database();
  int n = 0;
  SF_ASSIGN(auto st, db.prepare("DELETE FROM clips WHERE action = ?1 AND style = ?2 AND origin = 'generated'"));
  for (const auto& [action, style] : cells) {
    st.reset();
    SF_TRY(st.bind_all(action, style));
    SF_TRY(st.run());
    n += sqlite3_changes(db.handle());
  }
  return n;
}

Result<int> delete_generated_ids(corpus::Corpus& corpus, std::span<const std::int64_t> ids) {
  auto& db = corpus.database();
  int n = 0;
  SF_ASSIGN(auto st, db.prepare("DELETE FROM clips WHERE id = ?1 AND origin = 'generated'"));
  for (const std::int64_t id : ids) {
    st.reset();
    SF_TRY(st.bind_all(id));
    SF_TRY(st.run());
    n += sqlite3_changes(db.handle());
  }
  return n;
}

Result<int> delete_generated_take(corpus::Corpus& corpus, const corpus::ClipLabels& labels) {
  auto& db = corpus.database();
  SF_ASSIGN(auto st, db.prepare("DELETE FROM clips WHERE action = ?1 AND style = ?2 AND take = ?3 AND origin = 'generated'"));
  SF_TRY(st.bind_all(labels.action, labels.style, labels.take));
  SF_TRY(st.run());
  return sqlite3_changes(db.handle());
}

Result<std::int64_t> same_content_elsewhere(corpus::Corpus& corpus, const std::string& hash,
                                            const corpus::ClipLabels& labels) {
  SF_ASSIGN(auto st, corpus.database().prepare(
                         "SELECT id FROM clips WHERE hash = ?1 AND NOT (action = ?2 AND style = ?3 AND take = ?4 AND "
                         "origin = 'generated')"));
  SF_TRY(st.bind_all(hash, labels.action, labels.style, labels.take));
  SF_ASSIGN(const bool row, st.step());
  return row ? st.column_int(0) : std::int64_t{0};
}

}  // namespace stylefill::enhance
