// stylefill verify: the whole-corpus check that a fill does not do (a fill reads and
// checks only the frames it uses).
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>
#include <fstream>
#include <random>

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

TEST_CASE("verify: an overwritten page and a cut-short file are reported, and the other clips are still checked") {
  test::TempDir dir("verify-pages");
  const fs::path db = dir.path / "c.db";
  make_procedural_corpus(db, 0, 30.0);  // 30 s clips: several pages each
  const long long clips = test::sql_count(db, "SELECT count(*) FROM clips");
  const long long page = test::sql_count(db, "PRAGMA page_size");
  CHECK(page == 65536);  // a new corpus's pages
  const std::string bytes = test::slurp(db);
  REQUIRE(bytes.size() % static_cast<std::size_t>(page) == 0);
  auto write = [&](const fs::path& p, const std::string& b) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << b;
    REQUIRE(out.good());
  };
  // A middle page (a clip's frames or a b-tree page) overwritten whole.
  std::string bad = bytes;
  std::mt19937 rng(11);
  const std::size_t at = bytes.size() / static_cast<std::size_t>(page) / 2 * static_cast<std::size_t>(page);
  for (std::size_t i = at; i < at + static_cast<std::size_t>(page); ++i) bad[i] = static_cast<char>(rng());
  const fs::path over = dir.path / "over.db";
  write(over, bad);
  const test::CliRun o = test::run_cli({"verify", over.string(), "--json"}, dir.path / "over");
  CHECK(o.code == 1);
  const auto j = nlohmann::json::parse(o.out);  // findings, not a bare error
  CHECK(j["ok"] == false);
  CHECK(j["integrity"].size() + j["damaged"].size() > 0);
  if (!j.contains("listing_error")) CHECK(j["clips"] == clips);  // every clip was still looked at
  // Cut short inside its last page: the whole-pages check names it.
  const fs::path cut = dir.path / "cut.db";
  write(cut, bytes.substr(0, bytes.size() - 100));
  const test::CliRun c = test::run_cli({"verify", cut.string()}, dir.path / "cut");
  CHECK(c.code == 1);
  CHECK_MESSAGE(c.err.find("not a whole number of its 65536-byte pages") != std::string::npos, c.err);
}

}  // namespace verify_test
