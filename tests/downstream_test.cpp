// eval --downstream (paper Fig. 7): the three corpus versions, what trains each, and
// the report. The leak checks fail if any real clip of a held-out action reaches the
// limited or enhanced training set, or the fill's library; `full` is the control that
// shows the check sees such clips when they are there.
#include <doctest/doctest.h>

#include <set>

#include "cli_support.hpp"
#include "eval_support.hpp"
#include "stylefill/eval/downstream.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

// Ids of the styled clips of `actions` in the corpus, from the labels alone.
std::set<std::int64_t> styled_ids_of(const fs::path& db, const std::vector<std::string>& actions,
                                     const std::string& neutral) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  std::set<std::int64_t> out;
  const std::vector<corpus::ClipRecord> clips = c->list_clips().value();  // not a temporary's member
  for (const auto& r : clips)
    if (r.style != neutral && std::find(actions.begin(), actions.end(), r.action) != actions.end()) out.insert(r.id);
  return out;
}

// The ids of `ids` that are in `hidden`.
std::vector<std::int64_t> leaked(const std::vector<std::int64_t>& ids, const std::set<std::int64_t>& hidden) {
  std::vector<std::int64_t> out;
  for (auto id : ids)
    if (hidden.count(id)) out.push_back(id);
  return out;
}

// The leak invariants of every fold, from downstream.json's fold records.
void check_folds(const nlohmann::json& folds, const fs::path& db, const std::string& neutral, int* controls) {
  for (const auto& f : folds) {
    CAPTURE(f["name"].get<std::string>());
    const auto hidden = styled_ids_of(db, f["excluded_actions"].get<std::vector<std::string>>(), neutral);
    REQUIRE(!hidden.empty());
    CHECK(leaked(f["library_ids"].get<std::vector<std::int64_t>>(), hidden).empty());
    CHECK(leaked(f["limited_training_ids"].get<std::vector<std::int64_t>>(), hidden).empty());
    CHECK(leaked(f["enhanced_training_ids"].get<std::vector<std::int64_t>>(), hidden).empty());
    CHECK(f["enhanced_filled_clips"].get<int>() > 0);
    // limited and enhanced train on the same captured clips; enhanced adds filled ones.
    CHECK(f["limited_training_ids"] == f["enhanced_training_ids"]);
    *controls += static_cast<int>(f["full_training_size_per_scored_clip"].size());
  }
}

}  // namespace

TEST_CASE("downstream (procedural): limited and enhanced never train on a held-out clip, full does but never on the scored one") {
  test::TempDir dir("downstream-proc");
  const fs::path db = dir.path / "c.db";
  // Two takes of everything: enhanced's source comes from the other neutral take, and
  // full has another real take of every cell.
  test::make_eval_corpus(db, {"walk", "march", "wave", "squat"}, {}, 2);
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(c.ok());
  eval::DownstreamOptions o;
  o.families = "gait=walk+march";
  o.settings.foot_cleanup = false;  // procedural feet slide by construction
  auto rep = eval::run_downstream(*c, o);
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  const int styles = static_cast<int>(motion::procedural_styles().size());
  CHECK(rep->folds.size() == 3);  // gait, wave, squat
  CHECK(rep->cells.size() == static_cast<std::size_t>(4 * styles));

  // The very id lists the judges were trained from.
  for (const auto& f : rep->folds) {
    CAPTURE(f.name);
    const auto hidden = styled_ids_of(db, f.excluded_actions, "neutral");
    CHECK(hidden.size() == f.excluded_actions.size() * styles * 2);
    CHECK(leaked(f.library_ids, hidden).empty());
    CHECK(leaked(f.limited.captured_ids, hidden).empty());
    CHECK(leaked(f.enhanced.captured_ids, hidden).empty());
    CHECK(f.enhanced.filled == static_cast<int>(f.excluded_actions.size()) * styles * 2);  // a clip per neutral take
    // full: the control. The same check finds the held-out clips in it, all but the scored one.
    REQUIRE(f.full.size() == hidden.size());
    for (const auto& [scored, ts] : f.full) {
      CHECK(std::find(ts.captured_ids.begin(), ts.captured_ids.end(), scored) == ts.captured_ids.end());
      CHECK(leaked(ts.captured_ids, hidden).size() == hidden.size() - 1);
    }
  }
  // Exact style operators: the filled clips teach the classifier (enhanced beats
  // limited), the real ones more; every version of the transfer has pairs to score.
  std::array<int, 3> hits{};
  int real = 0;
  for (const auto& cell : rep->cells) {
    for (int v = 0; v < 3; ++v) hits[v] += cell.classifier_hits.at("ridge")[v];
    real += cell.real;
    CHECK(!cell.copy_back);
    for (int v = 0; v < 3; ++v) CHECK(cell.transfer_pairs[v] > 0);
    for (int v = 0; v < 3; ++v) CHECK(std::isfinite(cell.transfer_percent[v]));
  }
  CHECK(real == 4 * styles * 2);
  MESSAGE("procedural downstream, ridge: limited " << hits[0] << ", enhanced " << hits[1] << ", full " << hits[2] << " of " << real);
  CHECK(hits[1] > hits[0]);
  CHECK(hits[2] >= hits[1]);

  REQUIRE(eval::write_downstream_report(*rep, (dir.path / "r").string()).ok());
  const auto j = nlohmann::json::parse(test::slurp(dir.path / "r" / "downstream.json"));
  int controls = 0;
  check_folds(j["folds"], db, "neutral", &controls);
  CHECK(controls == 4 * styles * 2);
  const std::string md = test::slurp(dir.path / "r" / "downstream.md");
  CHECK(md.find("ridge limited | ridge enhanced | ridge full") != std::string::npos);
  CHECK(md.find("Same-action transfer") != std::string::npos);
  CHECK(test::slurp(dir.path / "r" / "downstream.svg").rfind("<svg", 0) == 0);
}

TEST_CASE("downstream (Bandai): eval --downstream --protocol family scores 70 test cells with no held-out clip in limited or enhanced") {
  const test::TempDir tmp("downstream-bandai");
  const auto data = test::bandai_dir();
  if (!data) return;
  const fs::path db = tmp.path / "c.db", out = tmp.path / "r";
  const test::CliRun imp = test::run_cli({"import", db.string(), data->string(), "--neutral", "normal"}, tmp.path / "log");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  const test::CliRun ev = test::run_cli({"eval", db.string(), "--downstream", "--protocol", "family", "--report", out.string()},
                                        tmp.path / "eval");
  REQUIRE_MESSAGE(ev.code == 0, ev.err);
  MESSAGE(ev.out);
  const auto j = nlohmann::json::parse(test::slurp(out / "downstream.json"));
  CHECK(j["summary"]["test"]["all"]["cells"] == 70);
  CHECK(j["summary"]["dev"]["all"]["cells"] == 70);
  int controls = 0;
  check_folds(j["folds"], db, "normal", &controls);
  CHECK(controls == 70 + 84);  // every scored real clip trained its own full classifier
  // Usage errors: two protocols, or the method-table options.
  CHECK(test::run_cli({"eval", db.string(), "--downstream", "--protocol", "action,family", "--report", out.string()},
                      tmp.path / "eval").code == 2);
  CHECK(test::run_cli({"eval", db.string(), "--downstream", "--disjoint-judges", "--report", out.string()},
                      tmp.path / "eval").code == 2);
  CHECK(test::run_cli({"eval", db.string(), "--downstream", "--protocol", "cell", "--report", out.string()},
                      tmp.path / "eval").code == 2);
}
