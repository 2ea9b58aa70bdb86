#include "stylefill/eval/setup.hpp"

#include <omp.h>

#include <set>

#include "stylefill/eval/features.hpp"
#include "stylefill/library/synthesize.hpp"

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

Result<std::vector<transfer::LibraryClip>> visible_library(std::span<const library::CapturedClip> captured,
                                                           const motion::MotionSettings& motion, const std::string& neutral,
                                                           const std::set<std::int64_t>& hidden, const std::string& source) {
  return library::build_library(captured, motion, neutral, [&](std::int64_t id) { return !hidden.count(id); }, source);
}

std::vector<transfer::LibraryClip> of_skeleton(std::span<const transfer::LibraryClip> library, const std::string& topology) {
  std::vector<transfer::LibraryClip> out;
  for (const auto& c : library)
    if (c.skeleton == topology) out.push_back(c);
  return out;
}

void JudgeSets::add(const std::string& action, int kind, const Eigen::VectorXd& x, const std::string& style) {
  auto& set = sets_[{action, kind}];
  set.first.push_back(x);
  set.second.push_back(style);
}

CentredRows JudgeSets::rows(const Families& families) const {
  CentredRows rows;
  for (const auto& [key, set] : sets_) rows.add(set.first, set.second, families.at(key.first));
  return rows;
}

Result<std::vector<Judge>> train_judges(std::span<const JudgeSpec> specs, const CentredRows& rows, int joints) {
  if (rows.x.empty()) return make_error(ErrorCode::usage, "no styled clip is left to train the style judges on");
  std::vector<Judge> out;
  for (const auto& spec : specs) out.push_back(Judge::train(spec, rows.x, rows.styles, joints, rows.groups));
  return out;
}

Result<std::vector<transfer::ClipResult>> synthesize(std::vector<transfer::LibraryClip> clips, const std::string& neutral,
                                                     const std::string& style, const transfer::TransferSettings& settings,
                                                     std::span<const motion::Animation> targets) {
  std::vector<int> lengths;
  for (const auto& t : targets) lengths.push_back(t.frame_count);
  SF_ASSIGN(auto synth, library::StyleSynthesizer::build(std::move(clips), neutral, style, settings, lengths, 1));
  std::vector<transfer::ClipResult> out;
  for (auto& r : synth->run(targets)) {
    if (!r.ok()) return r.take_error();
    out.push_back(std::move(*r));
  }
  return out;
}

}  // namespace stylefill::eval
