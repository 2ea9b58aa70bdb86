#pragma once
// Corpora the runner tests share (enhance_test, shard_test, slurm_test): a procedural
// one, made in code, and the real Bandai-1 clips imported, plus a fingerprint of what
// a fill wrote that two runs must agree on.

#include <doctest/doctest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "db_support.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/corpus/importer.hpp"
#include "stylefill/corpus/labels.hpp"
#include "stylefill/motion/procedural.hpp"
#include "support.hpp"

namespace {

using namespace stylefill;
namespace fs = std::filesystem;

// A procedural corpus: walk, wave, squat in neutral + proud/tired/angry; kick and
// march neutral only, with `extra_takes` more neutral takes each (more work items).
// walk, wave and squat in every procedural style (`source_takes` takes per cell), kick
// and march in neutral only (1 + extra_takes takes).
inline void make_procedural_corpus(const fs::path& db, int extra_takes = 0, double seconds = 3.0, int source_takes = 1) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::create);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  REQUIRE(c->set_neutral_style("neutral", false).ok());
  std::vector<motion::Animation> anims;
  std::vector<corpus::ClipLabels> labels;
  auto add = [&](const std::string& action, const std::string& style, int take, motion::Animation a) {
    anims.push_back(std::move(a));
    char t[8];
    std::snprintf(t, sizeof t, "%03d", take);
    labels.push_back({action + "_" + style + "_" + t, action, style, t});
  };
  for (const std::string action : {"walk", "wave", "squat"})
    for (int t = 1; t <= source_takes; ++t) {
      add(action, "neutral", t, *motion::procedural_action(action, seconds + 0.1 * (t - 1), 30, 2 * t - 1));
      for (const auto& st : motion::procedural_styles())
        add(action, st.name, t, *motion::apply_style(*motion::procedural_action(action, seconds, 30, 2 * t), st));
    }
  for (const std::string action : {"kick", "march"})
    for (int t = 1; t <= 1 + extra_takes; ++t) add(action, "neutral", t, *motion::procedural_action(action, seconds, 30, t));
  std::vector<corpus::NewClip> clips;
  for (std::size_t i = 0; i < anims.size(); ++i) clips.push_back({&anims[i], labels[i], corpus::Origin::captured, "", {}, {}});
  auto r = c->insert_clips(clips);
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
}

// Bandai-1 imported into `db` with neutral style "normal"; false (the caller returns)
// when the data is absent and not required.
inline bool import_bandai(const fs::path& db) {
  const auto files = test::bandai_files();
  if (files.empty()) return false;
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::create);
  REQUIRE(c.ok());
  REQUIRE(c->set_neutral_style("normal", false).ok());
  auto labeler = corpus::Labeler::from_template("dataset-1_{action}_{style}_{take}.bvh");
  REQUIRE(labeler.ok());
  std::vector<std::string> paths;
  for (const auto& f : files) paths.push_back(f.string());
  auto rep = corpus::import_files(*c, paths, *labeler, {});
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  return true;
}

// One line per clip in id order: id, labels, origin, content hash and provenance
// without its volatile part (job id, time). Two fills that agree on this wrote the
// same clips under the same ids with the same provenance.
inline std::vector<std::string> fill_fingerprint(const fs::path& db) {
  return test::sql_column(db, "SELECT c.id || ' ' || c.action || ' ' || c.style || ' ' || c.take || ' ' || c.name || ' ' || "
                              "c.origin || ' ' || c.hash || ' ' || coalesce(json_remove(p.document, '$.volatile'), '-') "
                              "FROM clips c LEFT JOIN provenance p ON p.clip_id = c.id ORDER BY c.id");
}

}  // namespace
