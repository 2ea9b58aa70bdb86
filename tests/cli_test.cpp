// The stylefill binary end to end: import, coverage, export and inspect, their exit
// codes (0 ok, 1 failure, 2 usage), messages on stderr and JSON on stdout.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "cli_support.hpp"
#include "corpus_support.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

using Run = test::CliRun;
using Args = std::vector<std::string>;

// Runs `stylefill ARGS...` with stdin closed; stdout and stderr captured (test::run_cli).
Run run(const Args& args) {
  static const test::TempDir io("cli-io");
  return test::run_cli(args, io.path / "run");
}

std::string p(const fs::path& path) { return path.string(); }

nlohmann::ordered_json coverage_json(const fs::path& db) {
  const Run r = run({"coverage", p(db), "--json"});
  REQUIRE_MESSAGE(r.code == 0, r.err);
  auto j = nlohmann::ordered_json::parse(r.out, nullptr, false);
  REQUIRE(!j.is_discarded());
  return j;
}

const char* kSummaryRe = "imported ([0-9]+), skipped ([0-9]+) \\(already present\\), rejected ([0-9]+)\n";

// The three counts of import's summary line.
std::array<int, 3> summary(const Run& r) {
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(r.out, m, std::regex(kSummaryRe)), r.out << r.err);
  return {std::stoi(m[1]), std::stoi(m[2]), std::stoi(m[3])};
}

}  // namespace

TEST_CASE("corpus cli: --help of every subcommand, and usage errors exit 2") {
  const Run help = run({"--help"});
  CHECK(help.code == 0);
  for (const char* sub : {"import", "coverage", "export", "inspect"}) {
    CAPTURE(sub);
    CHECK(help.out.find(sub) != std::string::npos);
    const Run h = run({sub, "--help"});
    CHECK(h.code == 0);
    CHECK(h.out.find("DB") != std::string::npos);
  }
  CHECK(run({"import", "--help"}).out.find("--name-template") != std::string::npos);
  test::TempDir dir("cli-usage");
  const fs::path db = dir.path / "c.db";
  test::write_text(dir.path / "l.csv", "path,action,style\n");
  for (const Args& args : std::vector<Args>{
           {}, {"frobnicate"}, {"import"}, {"import", p(db)}, {"import", p(db), p(dir.path / "missing")},
           {"import", p(db), p(dir.path), "--name-template", "{action}_{style}", "--labels", p(dir.path / "l.csv")},
           {"import", p(db), p(dir.path), "--no-such-flag"}, {"coverage"}, {"export", p(db)},
           {"inspect", p(db), "notanumber"}, {"eval", p(db), "--report", p(dir.path / "r"), "--holdout", "walk:a b"},
           {"eval", p(db), "--report", p(dir.path / "r"), "--holdout", "walk"},
           {"report", p(db), "-o", p(dir.path / "r.html"), "--cells", "walk:angry,"}}) {
    CAPTURE(nlohmann::json(args).dump());
    const Run r = run(args);
    CHECK(r.code == 2);
    CHECK(!r.err.empty());
  }
  CHECK(!fs::exists(db));
  // A bad template is a usage error found after parsing.
  const Run bad_tmpl = run({"import", p(db), p(dir.path), "--name-template", "{action}{style}"});
  CHECK(bad_tmpl.code == 2);
  CHECK(bad_tmpl.err.find("two placeholders") != std::string::npos);
}

TEST_CASE("corpus cli: coverage, export and inspect refuse a missing or foreign corpus without creating one") {
  test::TempDir dir("cli-missing");
  const fs::path db = dir.path / "none.db";
  for (const Args& args : std::vector<Args>{{"coverage", p(db)}, {"coverage", p(db), "--json"},
                                            {"export", p(db), p(dir.path / "out")}, {"inspect", p(db), "1"}}) {
    CAPTURE(nlohmann::json(args).dump());
    const Run r = run(args);
    CHECK(r.code == 1);
    CHECK(r.err.find(db.string() + ": corpus file does not exist") != std::string::npos);
    CHECK(r.out.empty());
  }
  CHECK(!fs::exists(db));
  CHECK(!fs::exists(dir.path / "out"));
  const fs::path garbage = dir.path / "garbage.db";
  test::write_text(garbage, std::string(2000, 'g'));
  const Run r = run({"coverage", p(garbage)});
  CHECK(r.code == 1);
  CHECK(r.err == "stylefill: " + garbage.string() + ": not a stylefill corpus: file is not a database\n");
  const Run imp = run({"import", p(garbage), p(dir.path)});
  CHECK(imp.code == 1);
  CHECK(test::slurp(garbage) == std::string(2000, 'g'));
}

TEST_CASE("corpus cli: malformed files are named with their line and the good one goes in, with --strict nothing") {
  test::TempDir dir("cli-malformed");
  const fs::path in = dir.path / "in";
  std::vector<fs::path> bad;
  for (const auto& b : test::malformed_bvhs()) {
    bad.push_back(in / ("dataset-1_broken_" + b.kind + "_001.bvh"));
    test::write_text(bad.back(), b.text);
  }
  test::write_text(in / "dataset-1_walk_happy_001.bvh", test::tiny_bvh());

  const fs::path strict_db = dir.path / "strict.db";
  const Run strict = run({"import", p(strict_db), p(in), "--strict"});
  CHECK(strict.code == 1);
  CHECK(summary(strict) == std::array<int, 3>{0, 0, static_cast<int>(bad.size())});
  CHECK(strict.err.find("--strict: nothing was imported") != std::string::npos);
  CHECK(coverage_json(strict_db)["cells"].empty());

  const fs::path db = dir.path / "c.db";
  const Run r = run({"import", p(db), p(in)});
  CHECK(r.code == 1);
  CHECK(summary(r) == std::array<int, 3>{1, 0, static_cast<int>(bad.size())});
  for (const fs::path& f : bad) {
    CAPTURE(f.string());
    // "stylefill: FILE:LINE:COL: reason" (LINE and COL are 1-based).
    const std::string head = "stylefill: " + f.string() + ":";
    const auto at = r.err.find(head);
    REQUIRE(at != std::string::npos);
    CHECK(std::regex_search(r.err.substr(at + head.size(), 20), std::regex("^[1-9][0-9]*:[1-9][0-9]*: ")));
  }
  const auto cov = coverage_json(db);
  REQUIRE(cov["cells"].size() == 1);
  CHECK(cov["cells"][0]["action"] == "walk");

  // Strict again, now with only good files: everything in one transaction.
  for (const fs::path& f : bad) fs::remove(f);
  test::write_text(in / "dataset-1_run_sad_001.bvh", test::tiny_bvh(3, 7.0));
  const Run ok = run({"import", p(strict_db), p(in), "--strict", "-v"});
  CHECK(ok.code == 0);
  CHECK(summary(ok) == std::array<int, 3>{2, 0, 0});
  CHECK(ok.out.find("imported as clip") != std::string::npos);
}

TEST_CASE("corpus cli: --labels CSV, and the neutral style is stored once") {
  test::TempDir dir("cli-labels");
  test::write_text(dir.path / "clips" / "first take.bvh", test::tiny_bvh(3, 1.0));
  test::write_text(dir.path / "clips" / "second.bvh", test::tiny_bvh(3, 2.0));
  test::write_text(dir.path / "labels.csv",
                   "path,action,style,take\n\"clips/first take.bvh\",walk,proud,1\nclips/second.bvh,Walk,Neutral,2\n");
  const fs::path db = dir.path / "c.db";
  // "first take" is no valid clip name: rejected by name, the other imported.
  const Run r = run({"import", p(db), p(dir.path / "clips"), "--labels", p(dir.path / "labels.csv")});
  CHECK(r.code == 1);
  CHECK(r.err.find("first take.bvh: clip name 'first take'") != std::string::npos);
  CHECK(summary(r) == std::array<int, 3>{1, 0, 1});
  const auto cov = coverage_json(db);
  CHECK(cov["neutral"] == "neutral");
  CHECK(cov["styles"] == nlohmann::ordered_json::array({"neutral"}));

  // A bad CSV row is reported with the CSV's name and line.
  test::write_text(dir.path / "bad.csv", "path,action,style\nclips/second.bvh,walk,\"proud\n");
  const Run bad = run({"import", p(db), p(dir.path / "clips"), "--labels", p(dir.path / "bad.csv")});
  CHECK(bad.code == 1);
  CHECK(bad.err.find((dir.path / "bad.csv").string() + ":2:") != std::string::npos);

  // Changing the neutral style needs --force.
  const Run change = run({"import", p(db), p(dir.path / "clips" / "second.bvh"), "--labels", p(dir.path / "labels.csv"),
                          "--neutral", "normal"});
  CHECK(change.code == 1);
  CHECK(change.err.find("--force") != std::string::npos);
  CHECK(coverage_json(db)["neutral"] == "neutral");
  const Run forced = run({"import", p(db), p(dir.path / "clips" / "second.bvh"), "--labels", p(dir.path / "labels.csv"),
                          "--neutral", "normal", "--force"});
  CHECK(forced.code == 0);
  CHECK(summary(forced) == std::array<int, 3>{0, 1, 0});
  CHECK(coverage_json(db)["neutral"] == "normal");
}

TEST_CASE("corpus cli (Bandai): import, coverage --json, re-import, inspect, export and re-import the export") {
  const auto data = test::bandai_dir();
  if (!data) return;
  test::TempDir dir("cli-bandai");
  const fs::path db = dir.path / "c.db";
  const Run imp = run({"import", p(db), p(*data), "--neutral", "normal"});
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  CHECK(imp.out == "imported 174, skipped 0 (already present), rejected 0\n");
  CHECK(imp.err.empty());  // no progress bar: stderr is not a terminal

  const auto cov = coverage_json(db);
  std::vector<std::string> keys;
  for (const auto& [k, v] : cov.items()) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"neutral", "actions", "styles", "cells", "missing"});
  CHECK(cov["neutral"] == "normal");
  CHECK(cov["actions"].size() == 16);
  CHECK(cov["styles"].size() == 15);
  CHECK(cov["cells"].size() == 156);
  CHECK(cov["missing"].size() == 84);
  int clips = 0;
  for (const auto& c : cov["cells"]) clips += c["captured"].get<int>() + c["generated"].get<int>();
  CHECK(clips == 174);
  for (const auto& m : cov["missing"]) CHECK(m["style"] != "normal");
  const Run table = run({"coverage", p(db)});
  CHECK(table.code == 0);
  CHECK(table.out.find("84 missing") != std::string::npos);
  CHECK(table.out.find("normal*") != std::string::npos);

  const Run again = run({"import", p(db), p(*data)});
  CHECK(again.code == 0);
  CHECK(again.out == "imported 0, skipped 174 (already present), rejected 0\n");

  const Run ins = run({"inspect", p(db), "1", "--json"});
  REQUIRE_MESSAGE(ins.code == 0, ins.err);
  const auto clip = nlohmann::json::parse(ins.out);
  CHECK(clip["id"] == 1);
  CHECK(clip["skeleton"]["joints"] == 22);
  CHECK(clip["skeleton"]["channels"] == 132);
  CHECK(clip["fps"].get<double>() == doctest::Approx(30).epsilon(1e-4));
  CHECK(clip["origin"] == "captured");
  CHECK(clip["source_path"].get<std::string>().ends_with(clip["name"].get<std::string>() + ".bvh"));
  const Run human = run({"inspect", p(db), "1"});
  CHECK(human.code == 0);
  CHECK(human.out.find("skeleton    ") != std::string::npos);
  CHECK(run({"inspect", p(db), "100000"}).code == 1);

  const fs::path out = dir.path / "out";
  const Run ex = run({"export", p(db), p(out)});
  REQUIRE_MESSAGE(ex.code == 0, ex.err);
  CHECK(ex.out.find("exported 174 clips") != std::string::npos);
  const Run twice = run({"export", p(db), p(out)});
  CHECK(twice.code == 1);
  CHECK(twice.err.find("--force") != std::string::npos);
  CHECK(run({"export", p(db), p(out), "--force"}).code == 0);

  const fs::path db2 = dir.path / "back.db";
  const Run back = run({"import", p(db2), p(out), "--neutral", "normal"});
  CHECK(back.code == 0);
  CHECK(summary(back) == std::array<int, 3>{174, 0, 0});
  CHECK(coverage_json(db2) == cov);
}
