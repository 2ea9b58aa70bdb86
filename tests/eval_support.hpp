#pragma once
// The procedural corpus the evaluation tests run on (tests/eval_test.cpp,
// tests/downstream_test.cpp).

#include <doctest/doctest.h>

#include <functional>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/motion/procedural.hpp"
#include "support.hpp"

namespace stylefill::test {

// Every action in neutral and in each procedural style, `takes` takes of each (take k
// is procedural take k, styled by the same operator, so a style is exactly its
// operator). `perturb(action, style)` says which clips get their channel values
// disturbed (the leakage tests).
inline void make_eval_corpus(const fs::path& db, const std::vector<std::string>& actions,
                             const std::function<bool(const std::string&, const std::string&)>& perturb = {},
                             int takes = 1) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::create);
  REQUIRE(c.ok());
  REQUIRE(c->set_neutral_style("neutral", false).ok());
  std::vector<motion::Animation> anims;
  std::vector<corpus::ClipLabels> labels;
  for (const std::string& action : actions)
    for (int t = 1; t <= takes; ++t) {
      const std::string take = "00" + std::to_string(t);
      anims.push_back(*motion::procedural_action(action, 3.0, 30, t));
      labels.push_back({action + "_neutral_" + take, action, "neutral", take});
      for (const auto& st : motion::procedural_styles()) {
        anims.push_back(*motion::apply_style(*motion::procedural_action(action, 3.0, 30, t), st));
        labels.push_back({action + "_" + st.name + "_" + take, action, st.name, take});
      }
    }
  for (std::size_t i = 0; i < anims.size(); ++i)
    if (perturb && perturb(labels[i].action, labels[i].style))
      for (std::size_t k = 0; k < anims[i].values.size(); k += 7) anims[i].values[k] += 3.0;
  std::vector<corpus::NewClip> clips;
  for (std::size_t i = 0; i < anims.size(); ++i) clips.push_back({&anims[i], labels[i], corpus::Origin::captured, "", {}, {}});
  REQUIRE(c->insert_clips(clips).ok());
}

}  // namespace stylefill::test
