// `inspect --explain` (enhance/explain.hpp): a fill's provenance lists only the largest
// shares, and the complete list recomputed from the corpus reproduces the digest it
// records. Procedural (6 takes per cell, 36 clips per database, runs without the data)
// and on Bandai-1 with its takes replicated, where the list is cut on real motion.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "db_support.hpp"
#include "enhance_support.hpp"
#include "stylefill/enhance/provenance.hpp"

namespace stylefill::explain_test {

namespace fs = std::filesystem;

nlohmann::json provenance_of(const fs::path& db, const std::string& id) {
  return nlohmann::json::parse(test::sql_column(db, "SELECT document FROM provenance WHERE clip_id = " + id).at(0));
}

// `inspect DB ID --explain --json`: the exit code and, when it printed one, the JSON.
std::pair<int, nlohmann::json> explain(const fs::path& db, const std::string& id, const fs::path& log) {
  const test::CliRun r = test::run_cli({"inspect", db.string(), id, "--explain", "--json"}, log);
  return {r.code, r.out.empty() ? nlohmann::json() : nlohmann::json::parse(r.out)};
}

// The generated clip's explanation matches its stored provenance, whose `used` is cut.
void check_explained(const fs::path& db, const std::string& id, std::size_t clips, const fs::path& log) {
  const nlohmann::json doc = provenance_of(db, id);
  CHECK(doc["schema_version"] == enhance::kProvenanceVersion);
  CHECK(doc["uses"]["count"] == clips);
  CHECK(doc["used"].size() == enhance::kMaxListedUses);
  CHECK(doc["uses"]["listed"] == enhance::kMaxListedUses);
  CHECK(doc["uses"]["listed_share"].get<double>() < 1.0);
  const auto [code, e] = explain(db, id, log);
  REQUIRE(code == 0);
  CHECK(e["matches"] == true);
  CHECK(e["used"].size() == clips);
  CHECK(e["uses"] == doc["uses"]);
  double total = 0;
  for (const auto& u : e["used"]) total += u["share"].get<double>();
  CHECK(total == doctest::Approx(2.0).epsilon(1e-9));  // each role's shares sum to 1
}

TEST_CASE("inspect --explain (procedural, 36 clips per database): the full list reproduces a cut provenance's digest, and damage, a captured clip and a stale fill are refused") {
  const test::TempDir dir("explain-synth");
  const fs::path db = dir.path / "c.db", log = dir.path / "log";
  make_procedural_corpus(db, 0, 3.0, 6);
  REQUIRE(test::run_cli({"enhance", db.string(), "--quiet"}, log).code == 0);
  const std::vector<std::string> ids = test::sql_column(db, "SELECT id FROM clips WHERE origin = 'generated' ORDER BY id");
  REQUIRE(ids.size() == 2 * motion::procedural_styles().size());  // kick and march, in each style
  for (const std::string& id : ids) {
    CAPTURE(id);
    check_explained(db, id, 36, log);
  }
  const std::string id = ids.front();
  const test::CliRun text = test::run_cli({"inspect", db.string(), id, "--explain"}, log);
  CHECK(text.code == 0);
  CHECK(text.out.find("36 clips with a share; its provenance (version 3) lists 32") != std::string::npos);

  // Damaged provenance: a listed share, the digest, the summary's structure.
  const std::string where = "UPDATE provenance SET document = ";
  std::string restore = provenance_of(db, id).dump();
  for (std::size_t at = restore.find('\''); at != std::string::npos; at = restore.find('\'', at + 2)) restore.insert(at, 1, '\'');
  auto put = [&](const std::string& expr) { test::exec_sql(db, where + expr + " WHERE clip_id = " + id); };
  auto put_back = [&] { test::exec_sql(db, where + "'" + restore + "' WHERE clip_id = " + id); };
  put("json_set(document, '$.used[0].share', 0.5)");
  auto [code, e] = explain(db, id, log);
  CHECK(code == 1);
  CHECK(e["listed_matches"] == false);
  CHECK(e["digest_matches"] == true);
  put_back();
  put("json_set(document, '$.uses.digest', '" + std::string(64, '0') + "')");
  std::tie(code, e) = explain(db, id, log);
  CHECK(code == 1);
  CHECK(e["digest_matches"] == false);
  CHECK(e["listed_matches"] == true);
  put_back();
  put("json_set(document, '$.uses.count', 'x')");
  const test::CliRun damaged = test::run_cli({"inspect", db.string(), id, "--explain"}, log);
  CHECK(damaged.code == 1);
  CHECK(damaged.err.find("/uses/count") != std::string::npos);
  put_back();
  CHECK(explain(db, id, log).first == 0);

  // A captured clip has nothing to explain: a usage error.
  const std::string captured = test::sql_column(db, "SELECT min(id) FROM clips WHERE origin = 'captured'").at(0);
  const test::CliRun not_generated = test::run_cli({"inspect", db.string(), captured, "--explain"}, log);
  CHECK(not_generated.code == 2);
  CHECK(not_generated.err.find("is captured") != std::string::npos);

  // A fill whose neutral clip is gone (removed behind the corpus's back here, as a
  // replace or a removal would) is stale, not damaged.
  {
    const std::string other = ids.back();  // march's, made from another neutral clip than kick's
    const std::string target = provenance_of(db, other)["wasDerivedFrom"]["id"].dump();
    REQUIRE(target != provenance_of(db, id)["wasDerivedFrom"]["id"].dump());
    test::exec_sql(db, "PRAGMA foreign_keys = OFF; DELETE FROM clips WHERE id = " + target);
    const test::CliRun gone = test::run_cli({"inspect", db.string(), other, "--explain"}, log);
    CHECK(gone.code == 1);
    CHECK_MESSAGE(gone.err.find("is stale: the neutral clip " + target + " it was made from is gone") != std::string::npos,
                  gone.err);
  }
  // A new neutral take moves the rotation reference: every fill is stale, and refused.
  {
    auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_write);
    REQUIRE(c.ok());
    const motion::Animation walk = *motion::procedural_action("walk", 3.3, 30, 41);
    const std::vector<corpus::NewClip> clip{{&walk, {"walk_neutral_041", "walk", "neutral", "041"}, corpus::Origin::captured, "", {}, {}}};
    REQUIRE(c->insert_clips(clip).ok());
  }
  const test::CliRun stale = test::run_cli({"inspect", db.string(), id, "--explain"}, log);
  CHECK(stale.code == 1);
  CHECK(stale.err.find("is stale") != std::string::npos);
}

TEST_CASE("inspect --explain (Bandai-1, takes replicated twice: 44 clips per database): the cut list's digest is reproduced on real motion") {
  const auto data = test::bandai_dir();
  if (!data) return;
  const test::TempDir dir("explain-bandai");
  const fs::path db = dir.path / "c.db", log = dir.path / "log", bvh = dir.path / "bvh";
  const int rc = std::system(("bash " + test::shell_quote(STYLEFILL_SOURCE_DIR "/scripts/data/replicate-takes") + " " +
                              test::shell_quote(data->string()) + " " + test::shell_quote(bvh.string()) + " 2 > /dev/null")
                                 .c_str());
  REQUIRE(rc == 0);
  REQUIRE(test::run_cli({"import", db.string(), bvh.string(), "--name-template", "dataset-1_{action}_{style}_{take}.bvh",
                         "--neutral", "normal"},
                        log)
              .code == 0);
  REQUIRE(test::run_cli({"enhance", db.string(), "--quiet", "--styles", "old", "--actions", "kick,punch"}, log).code == 0);
  const std::vector<std::string> ids = test::sql_column(db, "SELECT id FROM clips WHERE origin = 'generated' ORDER BY id");
  REQUIRE(ids.size() == 6);  // kick (1 take) and punch (2) x old, 2 copies each
  for (const std::string& id : ids) {
    CAPTURE(id);
    // old: 10 actions, 2 copies of walk's 2 takes and of every other action's one, neutral and old.
    check_explained(db, id, 44, log);
  }
}

}  // namespace stylefill::explain_test
