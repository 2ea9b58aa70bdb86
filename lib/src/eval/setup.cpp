#include "stylefill/eval/setup.hpp"

#include <omp.h>

#include <set>

#include "stylefill/eval/features.hpp"

namespace stylefill::eval {

Result<EvalCorpus> load_eval_corpus(const corpus::Corpus& corpus, const std::string& families_spec, int threads) {
  EvalCorpus ec;
  ec.source = corpus.path();
  SF_ASSIGN(ec.neutral, library::neutral_style_of(corpus));
  SF_ASSIGN(ec.captured, library::load_captured(corpus));
  if (ec.captured.empty()) return make_error(ErrorCode::not_found, "the corpus has no captured clips", corpus.path());
  const int n = static_cast<int>(ec.captured.size());
  ec.features.resize(ec.captured.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? threads : omp_get_max_threads())
  for (int i = 0; i < n; ++i) ec.features[i] = clip_features(ec.captured[i].animation);

  std::set<std::string> styles, actions;
  for (const auto& c : ec.captured) {
    styles.insert(c.record.style);
    actions.insert(c.record.action);
  }
  ec.styles.assign(styles.begin(), styles.end());
  ec.actions.assign(actions.begin(), actions.end());
  SF_ASSIGN(ec.families, make_families(ec.actions, families_spec));

  std::map<std::string, int> neutral_count;
  for (int i = 0; i < n; ++i)
    if (ec.captured[i].record.style == ec.neutral) {
      auto& m = ec.neutral_mean[ec.captured[i].record.action];
      m = m.size() ? Eigen::VectorXd(m + ec.features[i]) : ec.features[i];
      ++neutral_count[ec.captured[i].record.action];
    }
  for (auto& [a, m] : ec.neutral_mean) m /= neutral_count[a];

  std::set<std::pair<std::string, std::string>> present;
  for (const auto& c : ec.captured) present.insert({c.record.action, c.record.style});
  for (const auto& [a, s] : present)
    if (s != ec.neutral && ec.neutral_mean.count(a)) ec.evaluable.push_back({a, s});
  std::map<std::string, int> per_family;
  for (const auto& [a, s] : ec.evaluable) ++per_family[ec.families.at(a)];
  ec.split = assign_split(per_family);
  return ec;
}

}  // namespace stylefill::eval
