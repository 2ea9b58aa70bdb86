#include "stylefill/corpus/verify.hpp"

#include <omp.h>

#include <algorithm>
#include <optional>

namespace stylefill::corpus {

namespace {

constexpr std::size_t kChunk = 64;  // clips held at once
constexpr int kMaxFindings = 20;

// integrity_check's lines but "ok"; a failure to run it is a finding too.
void integrity(const Corpus& corpus, std::vector<std::string>& out) {
  auto st = corpus.database().prepare("PRAGMA integrity_check(" + std::to_string(kMaxFindings) + ")");
  if (!st.ok()) {
    out.push_back(st.error().message);
    return;
  }
  for (;;) {
    auto row = st->step();
    if (!row.ok()) {
      out.push_back(row.error().message);
      return;
    }
    if (!*row) return;
    const std::string line = st->column_text(0);
    if (line != "ok") out.push_back(line);
  }
}

}  // namespace

Result<VerifyReport> verify(const Corpus& corpus, int threads,
                            const std::function<void(std::int64_t, std::int64_t)>& progress) {
  VerifyReport report;
  SF_ASSIGN(const sql::ReadTransaction snapshot, sql::ReadTransaction::begin(corpus.database()));
  if (Status pages = check_whole_pages(corpus.database()); !pages.ok()) report.integrity.push_back(pages.error().message);
  integrity(corpus, report.integrity);
  auto listed = corpus.list_clips({});
  if (!listed.ok()) {
    report.listing_error = listed.error().message;
    return report;
  }
  const std::vector<ClipRecord>& records = *listed;
  const int workers = threads > 0 ? threads : omp_get_max_threads();
  for (std::size_t begin = 0; begin < records.size(); begin += kChunk) {
    const std::size_t end = std::min(records.size(), begin + kChunk);
    std::vector<std::optional<StoredFrames>> stored(end - begin);
    std::vector<std::string> why(end - begin);
    for (std::size_t i = begin; i < end; ++i) {
      auto f = corpus.read_frames(records[i].id);
      if (f.ok()) {
        stored[i - begin] = std::move(f).value();
      } else {
        why[i - begin] = f.error().message;
      }
    }
#pragma omp parallel for schedule(dynamic) num_threads(workers)
    for (int k = 0; k < static_cast<int>(stored.size()); ++k)
      if (stored[k]) {
        const Status st = stored[k]->check();
        if (!st.ok()) why[k] = "stored frames do not match the content hash (the file is damaged)";
      }
    for (std::size_t k = 0; k < stored.size(); ++k) {
      const ClipRecord& r = records[begin + k];
      ++report.clips;
      report.frames += r.frame_count;
      if (!why[k].empty()) report.damaged.push_back({r.id, r.name, why[k]});
    }
    if (progress) progress(static_cast<std::int64_t>(end), static_cast<std::int64_t>(records.size()));
  }
  return report;
}

}  // namespace stylefill::corpus
