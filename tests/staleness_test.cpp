// Stale fills, on the procedural corpus and the real Bandai one: plan lists them with
// their reasons, --check gates on them, --refresh makes exactly those again, and the
// corpus it leaves is, cell for cell and hash for hash, the one a fresh fill of the same
// captured clips makes.
#include <doctest/doctest.h>
#include <signal.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include "cli_support.hpp"
#include "db_support.hpp"
#include "stylefill/enhance/staleness.hpp"
#include "support.hpp"

namespace stylefill::staleness_test {

namespace fs = std::filesystem;

const std::string kTemplate = "dataset-1_{action}_{style}_{take}.bvh";

// The corpus as the property compares it: every clip's (action, style, take, origin)
// and content hash. Ids and provenance's `volatile` may differ.
std::map<std::string, std::string> cells(const fs::path& db) {
  std::map<std::string, std::string> out;
  for (const std::string& row : test::sql_column(db, "SELECT action || '/' || style || '/' || take || '/' || origin || "
                                                     "' ' || hash FROM clips"))
    out[row.substr(0, row.find(' '))] = row.substr(row.find(' ') + 1);
  return out;
}

// (id, hash) of every generated clip, by take label.
std::map<std::string, std::pair<std::string, std::string>> generated(const fs::path& db) {
  std::map<std::string, std::pair<std::string, std::string>> out;
  for (const std::string& row : test::sql_column(
           db, "SELECT action || '/' || style || '/' || take || ' ' || id || ' ' || hash FROM clips WHERE origin = 'generated'")) {
    const auto a = row.find(' '), b = row.find(' ', a + 1);
    out[row.substr(0, a)] = {row.substr(a + 1, b - a - 1), row.substr(b + 1)};
  }
  return out;
}

// A folder of links to the Bandai files, without `leave_out`, plus copies of `extra`
// files (in place of the Bandai files of their names, which are not linked).
fs::path bandai_subset(const fs::path& dir, const fs::path& data, std::set<std::string> leave_out,
                       const std::vector<fs::path>& extra = {}) {
  fs::create_directories(dir);
  for (const fs::path& f : extra) leave_out.insert(f.filename().string());
  for (const auto& e : fs::directory_iterator(data))
    if (!leave_out.count(e.path().filename().string())) fs::create_symlink(e.path(), dir / e.path().filename());
  for (const fs::path& f : extra) fs::copy_file(f, dir / f.filename());
  return dir;
}

// A copy of a Bandai clip with the root 1 cm further along X on every frame: other
// content, same rotations. Written as DIR/NAME.
fs::path shifted_clip(const fs::path& data, const std::string& from, const fs::path& dir, const std::string& name) {
  std::ifstream in(data / from);
  std::ofstream out((fs::create_directories(dir), dir / name));
  std::string line;
  bool motion = false;
  int header = 0;
  while (std::getline(in, line)) {
    if (line.rfind("MOTION", 0) == 0) motion = true;
    if (motion && header < 3) {
      ++header;
      out << line << '\n';
      continue;
    }
    if (!motion || line.empty()) {
      out << line << '\n';
      continue;
    }
    const auto sp = line.find(' ');
    out << std::to_string(std::stod(line.substr(0, sp)) + 1.0) << line.substr(sp) << '\n';
  }
  return dir / name;
}

void run_ok(const std::vector<std::string>& args, const fs::path& log) {
  const test::CliRun r = test::run_cli(args, log);
  REQUIRE_MESSAGE(r.code == 0, args[0] << ": " << r.err << r.out);
}

fs::path import_fill(const fs::path& db, const fs::path& folder, const fs::path& log) {
  run_ok({"import", db.string(), folder.string(), "--name-template", kTemplate, "--neutral", "normal"}, log);
  run_ok({"enhance", db.string(), "--quiet"}, log);
  return db;
}

// The issue's case: DIR/NAME holds Bandai without walk_old_002, filled; walk_old_002 is
// returned, for the caller to import.
fs::path filled_without_late_take(const fs::path& dir, const fs::path& data, const std::string& name,
                                  const fs::path& log, fs::path& late) {
  late = data / "dataset-1_walk_old_002.bvh";
  return import_fill(dir / name, bandai_subset(dir / "without", data, {late.filename().string()}), log);
}

nlohmann::json plan_json(const fs::path& db, const fs::path& log, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"plan", db.string(), "--json"};
  args.insert(args.end(), extra.begin(), extra.end());
  const test::CliRun r = test::run_cli(args, log);
  REQUIRE_MESSAGE(r.code == 0, r.err);
  return nlohmann::json::parse(r.out);
}

// Every stale clip of a plan: "action/style/take" -> its reasons joined by ','.
std::map<std::string, std::string> stale_of(const nlohmann::json& plan) {
  std::map<std::string, std::string> out;
  for (const auto& cell : plan["stale"])
    for (const auto& c : cell["clips"]) {
      std::string reasons;
      for (const auto& r : c["reasons"]) reasons += (reasons.empty() ? "" : ",") + r.get<std::string>();
      out[cell["action"].get<std::string>() + "/" + cell["style"].get<std::string>() + "/" + c["take"].get<std::string>()] =
          reasons;
    }
  return out;
}

int check_code(const fs::path& db, const fs::path& log) { return test::run_cli({"enhance", db.string(), "--check"}, log).code; }

TEST_CASE("staleness (procedural): a late styled clip stales its style's fill only, a late neutral one every fill, the import order changes no bit, and --refresh gives a fresh fill's corpus") {
  test::TempDir dir("stale-synth");
  const fs::path log = dir.path / "log";
  const fs::path a = test::synth_corpus(dir.path, "a.db");  // DIR/bvh, 13 clips, 3 cells
  const fs::path extra = test::extra_clip(dir.path);          // walk_proud_002
  // A second neutral take of kick, from the other synth run: a new target for kick's 3 cells.
  const fs::path kick2 = dir.path / "extra2" / "kick_neutral_002.bvh";
  fs::create_directories(kick2.parent_path());
  fs::copy_file(dir.path / "other" / "kick_neutral_001.bvh", kick2);
  const auto synth_import = [&](const fs::path& db, const fs::path& what) { run_ok(test::synth_import_args(db, what), log); };
  run_ok({"enhance", a.string(), "--quiet"}, log);
  CHECK(check_code(a, log) == 0);

  // The styled take: proud's database gains a pair, so kick x proud's fill is stale, alone.
  synth_import(a, extra);
  CHECK(stale_of(plan_json(a, log)) == std::map<std::string, std::string>{{"kick/proud/001-gen", "style_database"}});
  CHECK(check_code(a, log) == 1);
  run_ok({"enhance", a.string(), "--refresh", "--quiet"}, log);
  CHECK(check_code(a, log) == 0);

  // The neutral take: a new input for kick's 3 cells (plain enhance fills those), and the
  // reference moves, so the 3 fills there were are stale.
  synth_import(a, kick2);
  const auto stale = stale_of(plan_json(a, log));
  CHECK(stale.size() == 3);
  for (const auto& [take, reasons] : stale) CHECK(reasons == "rotation_reference");
  run_ok({"enhance", a.string(), "--refresh", "--quiet"}, log);
  CHECK(check_code(a, log) == 0);
  CHECK(test::sql_count(a, "SELECT count(*) FROM clips WHERE origin = 'generated'") == 6);

  // The same clips imported at once, and in the other order (the new takes first, the
  // rest in a second import), with and without the analysis cache: the same cells.
  fs::create_directories(dir.path / "all");
  for (const auto& e : fs::directory_iterator(dir.path / "bvh")) fs::copy_file(e.path(), dir.path / "all" / e.path().filename());
  fs::copy_file(extra, dir.path / "all" / extra.filename());
  fs::copy_file(kick2, dir.path / "all" / kick2.filename());
  const fs::path fresh = dir.path / "fresh.db", reversed = dir.path / "reversed.db";
  synth_import(fresh, dir.path / "all");
  run_ok({"enhance", fresh.string(), "--quiet", "--no-cache"}, log);
  synth_import(reversed, kick2);
  synth_import(reversed, extra);
  synth_import(reversed, dir.path / "bvh");  // its neutral clips sort before kick2: the sums are redone
  run_ok({"enhance", reversed.string(), "--quiet"}, log);
  CHECK(cells(a) == cells(fresh));
  CHECK(cells(reversed) == cells(fresh));
  CHECK(test::sql_column(reversed, "SELECT name FROM clips WHERE origin = 'captured' ORDER BY id") !=
        test::sql_column(fresh, "SELECT name FROM clips WHERE origin = 'captured' ORDER BY id"));  // other ids
  // Every source of a style gone: its fills are removed, as a fresh fill would not make them.
  test::exec_sql(a, "PRAGMA foreign_keys = ON; DELETE FROM clips WHERE style = 'tired' AND origin = 'captured'");
  CHECK(stale_of(plan_json(a, log)) == std::map<std::string, std::string>{{"kick/tired/001-gen", "cell_unfillable"},
                                                                          {"kick/tired/002-gen", "cell_unfillable"}});
  run_ok({"enhance", a.string(), "--refresh", "--quiet"}, log);
  CHECK(test::sql_count(a, "SELECT count(*) FROM clips WHERE style = 'tired'") == 0);
  CHECK(check_code(a, log) == 0);
  // Every refreshed or fresh clip records this tool's fill engine.
  for (const std::string& e : test::sql_column(a, "SELECT json_extract(document, '$.inputs.engine') FROM provenance"))
    CHECK(e == std::to_string(enhance::kFillEngine));
  // A clip of a newer fill engine is listed, and a refresh refuses to make it older.
  test::exec_sql(a, "UPDATE provenance SET document = json_set(document, '$.inputs.engine', 99) WHERE clip_id = "
                    "(SELECT min(id) FROM clips WHERE origin = 'generated')");
  CHECK(stale_of(plan_json(a, log)).size() == 1);
  CHECK(stale_of(plan_json(a, log)).begin()->second == "engine_newer");
  const test::CliRun newer = test::run_cli({"enhance", a.string(), "--refresh", "--quiet"}, log);
  CHECK(newer.code == 1);
  CHECK(newer.err.find("newer stylefill") != std::string::npos);
  CHECK(check_code(a, log) == 1);
}

TEST_CASE("staleness (Bandai): a styled clip imported after a fill stales its style's 9 fills only, --refresh makes those and gives a fresh fill's corpus") {
  test::TempDir dir("stale-added");
  const auto data = test::bandai_dir();
  if (!data) return;
  const fs::path log = dir.path / "log";
  fs::path late;
  const fs::path a = filled_without_late_take(dir.path, *data, "a.db", log, late);
  const fs::path fresh = import_fill(dir.path / "fresh.db", *data, log);
  CHECK(check_code(a, log) == 0);
  run_ok({"import", a.string(), late.string(), "--name-template", kTemplate}, log);
  const auto before = generated(a);
  REQUIRE(before.size() == 126);

  // plan: the 9 fills of style old, each because its style database changed.
  const auto stale = stale_of(plan_json(a, log));
  CHECK(stale.size() == 9);
  for (const auto& [take, reasons] : stale) {
    CAPTURE(take);
    CHECK(take.find("/old/") != std::string::npos);
    CHECK(reasons == "style_database");
  }
  // --max-clips-per-cell reaches the plan (1 input per cell; call has 2).
  for (const auto& cell : plan_json(a, log, {"--regenerate", "--max-clips-per-cell", "1"})["cells"])
    CHECK(cell["inputs"].size() == 1);
  const test::CliRun text = test::run_cli({"plan", a.string()}, log);
  CHECK(text.out.find("9 stale generated clips in 6 cells") != std::string::npos);
  // The default enhance fills missing cells only, and says how to refresh.
  const test::CliRun plain = test::run_cli({"enhance", a.string(), "--quiet"}, log);
  CHECK(plain.code == 0);
  CHECK(plain.out.find("9 generated clips in 6 cells are stale") != std::string::npos);
  CHECK(plain.out.find("--refresh") != std::string::npos);
  CHECK(generated(a) == before);
  // --check writes nothing and fails; --refresh rewrites exactly the 9.
  const std::string bytes = test::slurp(a);
  CHECK(check_code(a, log) == 1);
  CHECK(test::slurp(a) == bytes);
  run_ok({"enhance", a.string(), "--refresh", "--quiet"}, log);
  CHECK(check_code(a, log) == 0);
  const auto after = generated(a);
  int rewritten = 0;
  for (const auto& [take, id_hash] : after) {
    CAPTURE(take);
    REQUIRE(before.count(take));
    const bool old = take.find("/old/") != std::string::npos;
    CHECK((id_hash.first != before.at(take).first) == old);  // a new clip (id) for each stale one only
    rewritten += old;
  }
  CHECK(rewritten == 9);
  CHECK(cells(a) == cells(fresh));  // the property: (A, fill, B, refresh) == (A + B, fill)
  // A refreshed clip says what it replaced.
  const auto prov = nlohmann::json::parse(test::sql_column(
      a, "SELECT p.document FROM provenance p JOIN clips c ON c.id = p.clip_id WHERE c.style = 'old' LIMIT 1")[0]);
  CHECK(prov["volatile"]["replaces"]["reasons"] == nlohmann::json::array({"style_database"}));
  CHECK(prov["inputs"]["engine"].is_number_integer());

  // A settings change stales every fill; --refresh of one style makes its 9 again.
  const fs::path cfg = dir.path / "cfg.json";
  std::ofstream(cfg) << R"({"blend_width": 0.75})";
  const auto by_settings = stale_of(plan_json(a, log, {"--config", cfg.string()}));
  CHECK(by_settings.size() == 126);
  for (const auto& [take, reasons] : by_settings) CHECK(reasons == "settings");
  run_ok({"enhance", a.string(), "--refresh", "--quiet", "--config", cfg.string(), "--styles", "old"}, log);
  CHECK(stale_of(plan_json(a, log, {"--config", cfg.string()})).size() == 117);
  CHECK(stale_of(plan_json(a, log)).size() == 9);  // against the defaults: the 9 made with 0.75
  // A document from before inputs were recorded reads as stale, reason unrecorded.
  test::exec_sql(a, "UPDATE provenance SET document = json_remove(document, '$.inputs') WHERE clip_id = "
                    "(SELECT id FROM clips WHERE origin = 'generated' AND style = 'sad' ORDER BY id LIMIT 1)");
  const auto unrecorded = stale_of(plan_json(a, log));
  CHECK(unrecorded.size() == 10);
  CHECK(std::count_if(unrecorded.begin(), unrecorded.end(), [](const auto& kv) { return kv.second == "unrecorded"; }) == 1);
}

TEST_CASE("staleness (Bandai): a captured clip replaced by import --replace stales its own fills, a clip in a filled cell removes its fills, and the corpus ends as a fresh fill's") {
  test::TempDir dir("stale-replaced");
  const auto data = test::bandai_dir();
  if (!data) return;
  const fs::path log = dir.path / "log";
  const fs::path a = test::filled_bandai_corpus(dir.path).value();
  const fs::path mod = shifted_clip(*data, "dataset-1_kick_normal_001.bvh", dir.path / "mod", "dataset-1_kick_normal_001.bvh");
  // Without --replace the clip is refused, naming the file; with it, it replaces.
  const test::CliRun refused = test::run_cli({"import", a.string(), mod.string(), "--name-template", kTemplate}, log);
  CHECK(refused.code == 1);
  CHECK(refused.err.find(mod.string()) != std::string::npos);
  const test::CliRun replaced =
      test::run_cli({"import", a.string(), mod.string(), "--name-template", kTemplate, "--replace"}, log);
  REQUIRE_MESSAGE(replaced.code == 0, replaced.err);
  CHECK(replaced.out.find("1 replacing stored clips") != std::string::npos);
  // Its rotations are the same, so the rotation reference and the style databases (kick
  // has no styled clip) hold: only kick's own 14 fills are stale.
  const auto stale = stale_of(plan_json(a, log));
  CHECK(stale.size() == 14);
  for (const auto& [take, reasons] : stale) {
    CAPTURE(take);
    CHECK(take.rfind("kick/", 0) == 0);
    CHECK(reasons == "target_changed");
  }
  // A captured clip in a filled cell: that cell's fills are removed, not refreshed.
  const fs::path captured_old = shifted_clip(*data, "dataset-1_walk_old_001.bvh", dir.path / "mod2", "dataset-1_kick_old_001.bvh");
  run_ok({"import", a.string(), captured_old.string(), "--name-template", kTemplate}, log);
  const auto with_captured = stale_of(plan_json(a, log));
  CHECK(with_captured.at("kick/old/001-gen") == "cell_captured");
  // kick_old is a new styled clip of kick: every old database gains kick, so old's 8 other
  // fills are stale too.
  CHECK(with_captured.size() == 14 + 8);
  run_ok({"enhance", a.string(), "--refresh", "--quiet"}, log);
  CHECK(check_code(a, log) == 0);
  CHECK(test::sql_count(a, "SELECT count(*) FROM clips WHERE action = 'kick' AND style = 'old' AND origin = 'generated'") == 0);
  const fs::path folder = bandai_subset(dir.path / "changed", *data, {}, {mod, captured_old});
  const fs::path fresh = import_fill(dir.path / "fresh.db", folder, log);
  CHECK(cells(a) == cells(fresh));
}

TEST_CASE("staleness (Bandai): a sharded --refresh merged equals the single run, and a refresh killed mid-way leaves every clip old or new and completes on a rerun") {
  test::TempDir dir("stale-shards");
  const auto data = test::bandai_dir();
  if (!data) return;
  const fs::path log = dir.path / "log";
  fs::path late;
  const fs::path base = filled_without_late_take(dir.path, *data, "base.db", log, late);
  run_ok({"import", base.string(), late.string(), "--name-template", kTemplate}, log);
  const fs::path single = dir.path / "single.db", sharded = dir.path / "sharded.db", killed = dir.path / "killed.db";
  for (const fs::path& p : {single, sharded, killed}) fs::copy_file(base, p);
  run_ok({"enhance", single.string(), "--refresh", "--quiet"}, log);

  for (int k = 1; k <= 2; ++k)
    run_ok({"enhance", sharded.string(), "--refresh", "--quiet", "--shard", std::to_string(k) + "/2", "--output",
            (dir.path / ("s" + std::to_string(k) + ".db")).string()},
           log);
  run_ok({"merge", sharded.string(), (dir.path / "s1.db").string(), (dir.path / "s2.db").string()}, log);
  CHECK(cells(sharded) == cells(single));
  CHECK(check_code(sharded, log) == 0);

  // Killed after its 4th clip, with rounds of 2: 4 of the 9 are new, 5 still the old
  // ones; no cell lost a clip.
  const auto before = generated(killed);
  const test::CliRun k = test::run_cli({"enhance", killed.string(), "--refresh", "--quiet", "--batch-clips", "2"},
                                       dir.path / "killed", {test::test_hook_env("kill-after-clip:4")});
  REQUIRE(k.code == 128 + SIGKILL);
  const auto mid = generated(killed);
  CHECK(mid.size() == before.size());
  int renewed = 0;
  for (const auto& [take, id_hash] : mid) renewed += id_hash.first != before.at(take).first;
  CHECK(renewed == 4);
  CHECK(stale_of(plan_json(killed, log)).size() == 5);
  test::check_corpus_consistent(killed, false);
  run_ok({"enhance", killed.string(), "--refresh", "--quiet"}, log);
  CHECK(cells(killed) == cells(single));
}

}  // namespace stylefill::staleness_test
