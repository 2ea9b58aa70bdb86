#pragma once
// The runner's job records (the corpus's `jobs` table), private to enhance/: what a
// fill and a merge of shards write about themselves, and the --regenerate delete.

#include <cstdint>
#include <span>
#include <string>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/plan.hpp"
#include "stylefill/enhance/run.hpp"

namespace stylefill::enhance {

// The JSON recorded as a job's config: settings, filter, threads and the caller's extra.
nlohmann::json job_config(const EnhanceOptions& o);
// Inserts a running job of kind 'enhance'; its id.
Result<std::int64_t> start_job(corpus::Corpus& corpus, const nlohmann::json& config);
// We hold the corpus lock, so a job still marked running died without finishing
// (SIGKILL, power loss): record it as interrupted.
Status close_stale_jobs(corpus::Corpus& corpus);
// Sets the job's final status and the report's counts.
Status finish_job(corpus::Corpus& corpus, std::int64_t job, const std::string& status, const EnhanceReport& r);
// The (action, style) cells whose generated clips a --regenerate run replaces.
std::vector<std::pair<std::string, std::string>> replaced_cells(const Plan& plan);
// Drops the generated clips of these cells (their provenance goes with them: ON DELETE
// CASCADE); how many. Runs in the caller's transaction.
Result<int> delete_generated(corpus::Corpus& corpus, const std::vector<std::pair<std::string, std::string>>& cells);
// --refresh: drops these generated clips (the stale ones no input makes any more); how
// many. Runs in the caller's transaction.
Result<int> delete_generated_ids(corpus::Corpus& corpus, std::span<const std::int64_t> ids);
// --refresh: drops the generated clip of (action, style, take), which a new clip of that
// take replaces; how many (0 or 1). Runs in the caller's transaction.
Result<int> delete_generated_take(corpus::Corpus& corpus, const corpus::ClipLabels& labels);
// The clip other than the generated clip of `labels`' take that holds content `hash`, or
// 0: a refreshed clip that would be refused as a duplicate is found before its take's
// old clip is deleted.
Result<std::int64_t> same_content_elsewhere(corpus::Corpus& corpus, const std::string& hash,
                                            const corpus::ClipLabels& labels);

}  // namespace stylefill::enhance
