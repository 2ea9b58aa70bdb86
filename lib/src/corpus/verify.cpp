#include "stylefill/corpus/verify.hpp"

#include <omp.h>

#include <algorithm>

namespace stylefill::corpus {

namespace {

constexpr std::size_t kChunk = 64;  // clips held at once
constexpr int kMaxFindings = 20;

}  // namespace

Result<VerifyReport> verify(const Corpus& corpus, int threads,
                            const std::function<void(std::int64_t, std::int64_t)>& progress) {
  VerifyReport report;
  {
    SF_ASSIGN(sql::Statement st, corpus.database().prepare("PRAGMA integrity_check(" + std::to_string(kMaxFindings) + ")"));
    for (;;) {
      SF_ASSIGN(const bool row, st.step());
      if (!row) break;
      const std::string line = st.column_text(0);
      if (line != "ok") report.integrity.push_back(line);
    }
  }
  SF_ASSIGN(const std::vector<ClipRecord> records, corpus.list_clips({}));
  const int workers = threads > 0 ? threads : omp_get_max_threads();
  for (std::size_t begin = 0; begin < records.size(); begin += kChunk) {
    const std::size_t end = std::min(records.size(), begin + kChunk);
    std::vector<StoredFrames> stored;
    for (std::size_t i = begin; i < end; ++i) {
      SF_ASSIGN(StoredFrames f, corpus.read_frames(records[i].id));
      stored.push_back(std::move(f));
    }
    std::vector<char> bad(stored.size(), 0);
#pragma omp parallel for schedule(dynamic) num_threads(workers)
    for (int k = 0; k < static_cast<int>(stored.size()); ++k) bad[k] = stored[k].check().ok() ? 0 : 1;
    for (std::size_t k = 0; k < stored.size(); ++k) {
      const ClipRecord& r = records[begin + k];
      ++report.clips;
      report.frames += r.frame_count;
      if (bad[k]) report.damaged.push_back({r.id, r.name});
    }
    if (progress) progress(static_cast<std::int64_t>(end), static_cast<std::int64_t>(records.size()));
  }
  return report;
}

}  // namespace stylefill::corpus
