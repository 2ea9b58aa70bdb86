// stylefill verify: the whole-corpus check that a fill does not do (a fill reads and
// checks only the frames it uses).
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "db_support.hpp"
#include "enhance_support.hpp"
#include "stylefill/corpus/verify.hpp"

namespace verify_test {

using namespace stylefill;
namespace fs = std::filesystem;

TEST_CASE("verify: an intact corpus passes, and a clip whose frames were changed is named, read-only, exit 1") {
  test::TempDir dir("verify");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db);
  const long long clips = test::sql_count(db, "SELECT count(*) FROM clips");
  const long long frames = test::sql_count(db, "SELECT sum(frame_count) FROM clips");
  REQUIRE(clips > 3);
  {
    auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
    REQUIRE(c.ok());
    const auto r = corpus::verify(*c, 2);
    REQUIRE_MESSAGE(r.ok(), r.error().to_string());
    CHECK(r->ok());
    CHECK(r->clips == clips);
    CHECK(r->frames == frames);
  }
  const test::CliRun good = test::run_cli({"verify", db.string()}, dir.path / "good");
  CHECK(good.code == 0);
  CHECK(good.out == "verified " + std::to_string(clips) + " clips (" + std::to_string(frames) +
                        " frames): the file and every clip's frames are intact\n");

  // Two clips' frames changed in place, lengths kept: SQLite's structure holds.
  const std::vector<std::string> ids = test::sql_column(db, "SELECT id FROM clips ORDER BY id LIMIT 2 OFFSET 1");
  REQUIRE(ids.size() == 2);
  for (const auto& id : ids) test::exec_sql(db, "UPDATE clips SET frames = zeroblob(length(frames)) WHERE id = " + id);
  const std::string name = test::sql_column(db, "SELECT name FROM clips WHERE id = " + ids[0]).front();
  const std::string bytes = test::slurp(db);
  const test::CliRun bad = test::run_cli({"verify", db.string(), "--threads", "1"}, dir.path / "bad");
  CHECK(bad.code == 1);
  CHECK(bad.err.find("clip " + ids[0] + " (" + name + "): stored frames do not match the content hash") != std::string::npos);
  CHECK(bad.err.find("clip " + ids[1] + " (") != std::string::npos);
  CHECK(bad.out.find("2 damaged clips, 0 integrity findings") != std::string::npos);
  const test::CliRun js = test::run_cli({"verify", db.string(), "--json"}, dir.path / "json");
  CHECK(js.code == 1);
  const auto j = nlohmann::json::parse(js.out);
  CHECK(j["ok"] == false);
  CHECK(j["clips"] == clips);
  REQUIRE(j["damaged"].size() == 2);
  CHECK(j["damaged"][0]["id"] == std::stoll(ids[0]));
  CHECK(test::slurp(db) == bytes);  // read-only
}

}  // namespace verify_test
