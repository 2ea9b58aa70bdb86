// Export: the manifest, force, symbolic links, and atomicity. OUTDIR is always either
// what it was or the complete new export: after an error, an interrupt or a SIGKILL
// at any clip, and no staging folder outlives the next export.
#include <doctest/doctest.h>

#include <map>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "stylefill/corpus/export.hpp"

using namespace stylefill;
using namespace stylefill::corpus;
namespace fs = std::filesystem;

namespace {

Corpus open_new(const fs::path& p) {
  auto c = Corpus::open(p.string(), OpenMode::create);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  return std::move(c).value();
}

// Every entry below `dir` (links not followed) with its content, or "->target" for a
// link, or "/" for a folder: equal snapshots mean an untouched tree.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  if (!fs::exists(fs::symlink_status(dir))) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_symlink())
      out[rel] = "->" + fs::read_symlink(e.path()).string();
    else if (e.is_directory())
      out[rel] = "/";
    else
      out[rel] = test::slurp(e.path());
  }
  return out;
}

// The names in `dir` that are staging folders of an export.
std::vector<std::string> staging_left(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".stylefill-export-") != std::string::npos)
      out.push_back(e.path().filename().string());
  return out;
}

// A corpus of one captured and one generated clip.
Corpus two_clip_corpus(const fs::path& db, const motion::Animation& a, const motion::Animation& g) {
  Corpus c = open_new(db);
  NewClip ca;
  ca.animation = &a;
  ca.labels = {"Clip.A", "walk", "happy", "1"};
  REQUIRE(c.insert_clip(ca).ok());
  NewClip cg;
  cg.animation = &g;
  cg.labels = {"gen_1", "walk", "sad", "g1"};
  cg.origin = Origin::generated;
  cg.provenance = nlohmann::json{{"from", 1}};
  REQUIRE(c.insert_clip(cg).ok());
  return c;
}

}  // namespace

TEST_CASE("export: the manifest, force replaces only an earlier export, and OUTDIR as a link or a file is refused") {
  test::TempDir tmp("export-force");
  const motion::Animation a = test::tiny_animation(3, 0.0), g = test::tiny_animation(3, 1.0);
  Corpus c = two_clip_corpus(tmp.path / "c.db", a, g);

  const fs::path out = tmp.path / "deeper" / "out";  // the parent is created too
  REQUIRE(export_corpus(c, out.string()).ok());
  CHECK(fs::is_regular_file(out / "walk" / "happy" / "Clip.A.bvh"));
  const auto m = nlohmann::json::parse(test::slurp(out / "manifest.json"));
  REQUIRE(m["clips"].size() == 2);
  CHECK(m["clips"][1]["provenance"]["from"] == 1);
  CHECK(m["clips"][1]["origin"] == "generated");
  CHECK(m["clips"][0]["path"] == "walk/happy/Clip.A.bvh");
  CHECK(!m["clips"][0].contains("provenance"));
  CHECK(staging_left(out.parent_path()).empty());

  // Without force a non-empty OUTDIR is refused, untouched.
  const auto first = snapshot(out);
  CHECK(export_corpus(c, out.string()).error().code == ErrorCode::conflict);
  CHECK(snapshot(out) == first);

  // Force never replaces a folder that is not a finished stylefill export.
  const fs::path mine = tmp.path / "mine";
  test::write_text(mine / "thesis.tex", "precious\n");
  const auto refused = export_corpus(c, mine.string(), {.force = true});
  REQUIRE(!refused.ok());
  CHECK(refused.error().code == ErrorCode::conflict);
  CHECK(refused.error().message.find("not a finished stylefill export") != std::string::npos);
  CHECK(test::slurp(mine / "thesis.tex") == "precious\n");
  test::write_text(mine / "manifest.json", "{\"format\": \"something-else\"}\n");
  CHECK(export_corpus(c, mine.string(), {.force = true}).error().code == ErrorCode::conflict);
  CHECK(staging_left(tmp.path).empty());

  // An empty OUTDIR needs no force.
  fs::create_directories(tmp.path / "empty");
  REQUIRE(export_corpus(c, (tmp.path / "empty").string()).ok());
  CHECK(fs::is_regular_file(tmp.path / "empty" / "manifest.json"));

  // OUTDIR itself a link, or a file: refused, nothing written through the link.
  const fs::path elsewhere = tmp.path / "elsewhere";
  fs::create_directories(elsewhere);
  fs::create_directory_symlink(elsewhere, tmp.path / "link");
  const auto to_link = export_corpus(c, (tmp.path / "link").string(), {.force = true});
  REQUIRE(!to_link.ok());
  CHECK(to_link.error().message.find("symbolic link") != std::string::npos);
  test::write_text(tmp.path / "file", "x");
  CHECK(!export_corpus(c, (tmp.path / "file").string(), {.force = true}).ok());
  CHECK(fs::is_empty(elsewhere));

  // Force replaces the earlier export as a whole: a file that is not in the new
  // export goes, generated clips only when asked.
  test::write_text(out / "walk" / "happy" / "stale.bvh", "old\n");
  const auto only_gen = export_corpus(c, out.string(), {.generated_only = true, .force = true});
  REQUIRE_MESSAGE(only_gen.ok(), only_gen.error().to_string());
  CHECK(only_gen->clips == 1);
  CHECK(only_gen->warnings.empty());
  CHECK(fs::is_regular_file(out / "walk" / "sad" / "gen_1.bvh"));
  CHECK(!fs::exists(out / "walk" / "happy"));
  CHECK(staging_left(out.parent_path()).empty());
}

TEST_CASE("export: links planted in an earlier export are removed, never followed, when force replaces it") {
  test::TempDir tmp("export-links");
  const motion::Animation a = test::tiny_animation(3, 0.0), g = test::tiny_animation(3, 1.0);
  Corpus c = two_clip_corpus(tmp.path / "c.db", a, g);
  const fs::path out = tmp.path / "out", elsewhere = tmp.path / "elsewhere";
  REQUIRE(export_corpus(c, out.string()).ok());
  test::write_text(elsewhere / "victim.bvh", "precious\n");
  test::write_text(elsewhere / "sub" / "victim.json", "precious\n");
  const auto outside = snapshot(elsewhere);

  // A linked {style} folder, a linked {action} folder and a linked clip file.
  fs::remove_all(out / "walk" / "sad");
  fs::create_directory_symlink(elsewhere / "sub", out / "walk" / "sad");
  fs::create_directory_symlink(elsewhere, out / "kick");
  fs::remove(out / "walk" / "happy" / "Clip.A.bvh");
  fs::create_symlink(elsewhere / "victim.bvh", out / "walk" / "happy" / "Clip.A.bvh");
  const auto rep = export_corpus(c, out.string(), {.force = true});
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  CHECK(snapshot(elsewhere) == outside);
  CHECK(fs::is_directory(fs::symlink_status(out / "walk" / "sad")));
  CHECK(fs::is_regular_file(fs::symlink_status(out / "walk" / "happy" / "Clip.A.bvh")));
  CHECK(!fs::exists(fs::symlink_status(out / "kick")));

  // A manifest.json that is a link does not make a folder an export.
  fs::remove(out / "manifest.json");
  test::write_text(elsewhere / "manifest.json", "{\"format\": \"stylefill-export\"}\n");
  fs::create_symlink(elsewhere / "manifest.json", out / "manifest.json");
  const auto before = snapshot(out);
  CHECK(export_corpus(c, out.string(), {.force = true}).error().code == ErrorCode::conflict);
  CHECK(snapshot(out) == before);
}

TEST_CASE("export: an error or an interrupt midway leaves OUTDIR as it was and no staging folder") {
  test::TempDir tmp("export-fail");
  const motion::Animation a = test::tiny_animation(3, 0.0), g = test::tiny_animation(3, 1.0);
  Corpus c = two_clip_corpus(tmp.path / "c.db", a, g);
  const fs::path out = tmp.path / "out";
  REQUIRE(export_corpus(c, out.string(), {.generated_only = true}).ok());
  const auto old = snapshot(out);

  std::atomic<bool> cancel{false};
  ExportOptions o;
  o.force = true;
  o.cancel = &cancel;
  o.progress = [&](int done, int) { cancel = done == 1; };
  const auto interrupted = export_corpus(c, out.string(), o);
  REQUIRE(!interrupted.ok());
  CHECK(interrupted.error().code == ErrorCode::interrupted);
  CHECK(interrupted.error().message.find(out.string() + " was left as it was") != std::string::npos);
  CHECK(snapshot(out) == old);
  CHECK(staging_left(tmp.path).empty());

  // A damaged clip, found after a file was written.
  REQUIRE(c.database().exec("UPDATE clips SET frames = zeroblob(length(frames)) WHERE name = 'gen_1'").ok());
  const auto bad = export_corpus(c, out.string(), {.force = true});
  REQUIRE(!bad.ok());
  CHECK(bad.error().message.find("do not match the content hash") != std::string::npos);
  CHECK(snapshot(out) == old);
  CHECK(staging_left(tmp.path).empty());
  // An empty OUTDIR that gets a file while the export is written: the file is the
  // user's, so the new export is not swapped in, and the file stays.
  {
    test::TempDir t2("export-race");
    const motion::Animation a2 = test::tiny_animation(3, 0.0), g2 = test::tiny_animation(3, 1.0);
    Corpus c2 = two_clip_corpus(t2.path / "c.db", a2, g2);
    const fs::path empty = t2.path / "empty";
    fs::create_directories(empty);
    ExportOptions race;
    race.progress = [&](int done, int) {
      if (done == 1) test::write_text(empty / "notes.txt", "mine\n");
    };
    const auto raced = export_corpus(c2, empty.string(), race);
    REQUIRE(!raced.ok());
    CHECK(raced.error().code == ErrorCode::conflict);
    CHECK(raced.error().message.find("got files while the export was written") != std::string::npos);
    CHECK(snapshot(empty) == std::map<std::string, std::string>{{"notes.txt", "mine\n"}});
    CHECK(staging_left(t2.path).empty());
  }
  // The same into a new folder: it is never created.
  CHECK(!export_corpus(c, (tmp.path / "new").string()).ok());
  CHECK(!fs::exists(tmp.path / "new"));
  CHECK(staging_left(tmp.path).empty());
}

TEST_CASE("export (cli): SIGKILL at every clip leaves OUTDIR old or complete, and the next export clears the staging") {
  test::TempDir dir("export-kill");
  const fs::path db = test::synth_corpus(dir.path);
  const fs::path out = dir.path / "out";
  // The old state: a generated-only export of the corpus before enhance.
  const test::CliRun first = test::run_cli({"export", db.string(), out.string()}, dir.path / "first");
  REQUIRE_MESSAGE(first.code == 0, first.err);
  const auto old = snapshot(out);
  const test::CliRun enh = test::run_cli({"enhance", db.string(), "--quiet"}, dir.path / "enhance");
  REQUIRE_MESSAGE(enh.code == 0, enh.err);
  const fs::path ref = dir.path / "ref";
  REQUIRE(test::run_cli({"export", db.string(), ref.string()}, dir.path / "ref").code == 0);
  const auto fresh = snapshot(ref);
  const int clips = static_cast<int>(nlohmann::json::parse(test::slurp(ref / "manifest.json"))["clip_count"]);
  REQUIRE(clips > 2);

  for (const int n : {1, clips / 2, clips}) {
    CAPTURE(n);
    const test::CliRun killed = test::run_cli({"export", db.string(), out.string(), "--force"}, dir.path / "killed",
                                              {test::test_hook_env("kill-after-file:" + std::to_string(n))});
    CHECK(killed.code == 128 + SIGKILL);
    CHECK(snapshot(out) == old);
    CHECK(staging_left(dir.path).size() == 1);  // the killed export's, cleared by the next one
  }
  const test::CliRun done = test::run_cli({"export", db.string(), out.string(), "--force"}, dir.path / "done");
  REQUIRE_MESSAGE(done.code == 0, done.err);
  CHECK(staging_left(dir.path).empty());
  CHECK(snapshot(out) == fresh);  // byte for byte the export of an uninterrupted run
}
