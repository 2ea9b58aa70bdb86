// Hostile input at the command line: labels that would reach export paths or SQL,
// export folders full of links, and BVH files built to exhaust memory or time. Each
// is refused with a message naming the file, nothing of it is stored, nothing is
// written outside OUTDIR, and memory stays bounded.
#include <doctest/doctest.h>
#include <sys/stat.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "db_support.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

const char* kTemplate = "dataset-1_{action}_{style}_{take}.bvh";

std::vector<std::string> import_args(const fs::path& db, const std::vector<fs::path>& paths,
                                     const std::vector<std::string>& extra = {"--name-template", kTemplate}) {
  std::vector<std::string> args = {"import", db.string()};
  for (const auto& p : paths) args.push_back(p.string());
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// The three counts of import's summary line.
std::array<int, 3> summary(const test::CliRun& r) {
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(r.out, m, std::regex("imported ([0-9]+), skipped ([0-9]+) \\(already present\\), rejected ([0-9]+)\n")),
                  r.out << r.err);
  return {std::stoi(m[1]), std::stoi(m[2]), std::stoi(m[3])};
}

// The tables are all there and hold exactly the given clip labels.
void check_only_clips(const fs::path& db, const std::vector<std::string>& labels) {
  CHECK(test::sql_column(db, "SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name") ==
        std::vector<std::string>{"analysis_cache", "analysis_reference", "clips", "jobs", "meta", "provenance", "skeletons"});
  CHECK(test::sql_column(db, "SELECT action || '/' || style || '/' || take FROM clips ORDER BY id") == labels);
}

// Every path below `dir`, relative to it.
std::vector<std::string> tree(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.push_back(fs::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST_CASE("hostile input (cli): labels with SQL, path pieces, control bytes, lookalikes or 200 characters in file names are rejected by name") {
  test::TempDir dir("hostile-names");
  const fs::path in = dir.path / "in";
  struct Bad {
    std::string part;    // file name between "dataset-1_" and ".bvh"
    std::string quoted;  // the label as the message quotes it
  };
  const std::vector<Bad> bad = {
      {".._angry_001", "'..'"},
      {"walk_x';DROP TABLE clips;--_001", "'x';DROP TABLE clips;--'"},
      {"walk_x\" OR \"1\"=\"1_001", "'x\" OR \"1\"=\"1'"},
      {"walk_it's_001", "'it's'"},
      {"walk_a\\b_001", "'a\\b'"},
      {"walk_angry_0\n01", "'0\\x0a01'"},
      {std::string(200, 'a') + "_angry_001", "is longer than 64 characters"},
      {"walk_\xd0\xb0ngry_001", "'\\xd0\\xb0ngry'"},
      {"walk_\xef\xbd\x81ngry_001", "'\\xef\\xbd\\x81ngry'"},
      {"walk_angry\xe2\x80\x8b_001", "'angry\\xe2\\x80\\x8b'"},
  };
  for (std::size_t i = 0; i < bad.size(); ++i)
    test::write_text(in / ("dataset-1_" + bad[i].part + ".bvh"), test::tiny_bvh(3, 10.0 * (i + 1)));
  test::write_text(in / "dataset-1_walk_angry_001.bvh", test::tiny_bvh(3, 0.0));
  const fs::path db = dir.path / "c.db";
  const test::CliRun r = test::run_cli(import_args(db, {in}), dir.path / "import");
  CHECK(r.code == 1);
  CHECK(summary(r) == std::array<int, 3>{1, 0, static_cast<int>(bad.size())});
  for (const Bad& b : bad) {
    const std::string file = (in / ("dataset-1_" + b.part + ".bvh")).string();
    CAPTURE(b.quoted);
    const auto at = r.err.find("stylefill: " + file + ": ");
    REQUIRE_MESSAGE(at != std::string::npos, r.err);
    const std::string line = r.err.substr(at, r.err.find('\n', at + file.size() + 12) - at);
    CHECK_MESSAGE(line.find(" label ") != std::string::npos, line);
    CHECK_MESSAGE(line.find(b.quoted) != std::string::npos, line);
  }
  check_only_clips(db, {"walk/angry/001"});
  test::check_corpus_consistent(db);
  // What export writes is only the good clip, inside OUTDIR.
  const fs::path out = dir.path / "out";
  REQUIRE(test::run_cli({"export", db.string(), out.string()}, dir.path / "export").code == 0);
  CHECK(tree(out) == std::vector<std::string>{"manifest.json", "walk", "walk/angry", "walk/angry/dataset-1_walk_angry_001.bvh"});
}

TEST_CASE("hostile input (cli): a labels CSV with a hostile action, style or take is refused by line before the corpus is created") {
  test::TempDir dir("hostile-csv");
  test::write_text(dir.path / "clips" / "good.bvh", test::tiny_bvh(3, 0.0));
  test::write_text(dir.path / "clips" / "other.bvh", test::tiny_bvh(3, 1.0));
  const std::vector<std::pair<std::string, std::string>> values = {
      {"../../etc", "'../../etc'"},
      {"a/b", "'a/b'"},
      {"/abs", "'/abs'"},
      {"'; DROP TABLE clips; --", "''; DROP TABLE clips; --'"},
      {"\"\"\"q\"\"\"", "'\"q\"'"},  // CSV-quoted "q"
      {std::string(65, 'x'), "longer than 64"},
      {"\xd0\xb0ngry", "'\\xd0\\xb0ngry'"},
      {"\xef\xbd\x81ngry", "'\\xef\\xbd\\x81ngry'"},
      {"\"multi\nline\"", "'multi\\x0aline'"},
  };
  int k = 0;
  for (const auto& entry : values) {
    const std::string& value = entry.first;  // not a structured binding (clang 14, see report_test)
    const std::string& quoted = entry.second;
    for (const char* column : {"action", "style", "take"}) {
      CAPTURE(value);
      CAPTURE(column);
      const fs::path csv = dir.path / ("labels" + std::to_string(k) + ".csv");
      const fs::path db = dir.path / ("c" + std::to_string(k++) + ".db");
      const std::string v = value;
      const std::string row = std::string(column) == "action" ? v + ",angry,1"
                              : std::string(column) == "style" ? "walk," + v + ",1"
                                                               : "walk,angry," + v;
      test::write_text(csv, "path,action,style,take\nclips/good.bvh,walk,angry,0\nclips/other.bvh," + row + "\n");
      const test::CliRun r = test::run_cli(import_args(db, {dir.path / "clips"}, {"--labels", csv.string()}), dir.path / "import");
      CHECK(r.code == 1);
      CHECK_MESSAGE(r.err.rfind("stylefill: " + csv.string() + ":3: " + column + " label ", 0) == 0, r.err);
      CHECK_MESSAGE(r.err.find(quoted) != std::string::npos, r.err);
      CHECK(!fs::exists(db));
    }
  }
  // A NUL byte anywhere in the CSV: refused by line and column.
  const fs::path nul = dir.path / "nul.csv";
  test::write_text(nul, std::string("path,action,style\nclips/good.bvh,wa\0lk,angry\n", 44));
  const test::CliRun r = test::run_cli(import_args(dir.path / "nul.db", {dir.path / "clips"}, {"--labels", nul.string()}),
                                       dir.path / "import");
  CHECK(r.code == 1);
  CHECK_MESSAGE(r.err.rfind("stylefill: " + nul.string() + ":2:18: ", 0) == 0, r.err);
  CHECK(!fs::exists(dir.path / "nul.db"));
  // And a hostile --neutral, before anything is created.
  const test::CliRun n = test::run_cli(import_args(dir.path / "n.db", {dir.path / "clips"}, {"--neutral", "../x"}),
                                       dir.path / "neutral");
  CHECK(n.code == 1);
  CHECK(n.err == "stylefill: --neutral: neutral style label '../x': labels may only contain a-z, 0-9, '_' and '-'\n");
  CHECK(!fs::exists(dir.path / "n.db"));
}

TEST_CASE("hostile input (cli): export never follows a link in OUTDIR out of it") {
  test::TempDir dir("hostile-export");
  const fs::path db = test::synth_corpus(dir.path);
  const fs::path out = dir.path / "out", elsewhere = dir.path / "elsewhere";
  fs::create_directories(elsewhere);
  test::write_text(elsewhere / "victim", "precious\n");
  const auto outside_untouched = [&] {
    CHECK(tree(elsewhere) == std::vector<std::string>{"victim"});
    CHECK(test::slurp(elsewhere / "victim") == "precious\n");
  };
  // A folder with links in it that is not an export: --force refuses to replace it.
  fs::create_directories(out / "walk");
  fs::create_directory_symlink(elsewhere, out / "kick");
  fs::create_directory_symlink(elsewhere, out / "walk" / "angry");
  const test::CliRun mine = test::run_cli({"export", db.string(), out.string(), "--force"}, dir.path / "export");
  CHECK(mine.code == 1);
  CHECK(mine.err == "stylefill: " + out.string() + ": folder is not empty and is not a finished stylefill export (no "
                    "stylefill manifest.json), so force will not replace it; remove it or export into a new folder\n");
  outside_untouched();
  // An earlier export with links planted in it: replaced whole, no link followed.
  fs::remove_all(out);
  REQUIRE(test::run_cli({"export", db.string(), out.string()}, dir.path / "export").code == 0);
  fs::create_directory_symlink(elsewhere, out / "planted");
  fs::remove_all(out / "walk" / "angry");
  fs::create_directory_symlink(elsewhere, out / "walk" / "angry");
  const test::CliRun ok = test::run_cli({"export", db.string(), out.string(), "--force"}, dir.path / "export");
  CHECK_MESSAGE(ok.code == 0, ok.err);
  outside_untouched();
  CHECK(fs::is_directory(fs::symlink_status(out / "walk" / "angry")));
  CHECK(fs::is_regular_file(fs::symlink_status(out / "walk" / "angry" / "walk_angry_001.bvh")));
  CHECK(!fs::exists(fs::symlink_status(out / "planted")));
  // OUTDIR itself a link: refused.
  fs::create_directory_symlink(elsewhere, dir.path / "link");
  const test::CliRun to_link = test::run_cli({"export", db.string(), (dir.path / "link").string(), "--force"}, dir.path / "export");
  CHECK(to_link.code == 1);
  CHECK(to_link.err.find("is a symbolic link") != std::string::npos);
  outside_untouched();
}

TEST_CASE("hostile input (cli): BVH files claiming billions of frames, 1 GB lines, deep nesting or 10,000 joints are refused in bounded memory") {
  test::TempDir dir("hostile-bvh");
  const fs::path in = dir.path / "in";
  fs::create_directories(in);
  const std::string tiny = test::tiny_bvh();
  const std::uintmax_t gb = 1000000000;
  const std::string mib(std::size_t{1} << 20, '7');
  std::string deep = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
  for (int i = 1; i < 100000; ++i) deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  std::string wide = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
  for (int i = 0; i < 10000; ++i) wide += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n";
  struct Case {
    std::string kind;  // a valid label: the file is dataset-1_hostile_KIND_001.bvh
    const char* says;
  };
  const std::vector<Case> cases = {
      {"billions", "Frames: 3000000000 with 9 channels is more than the limit of 16777216 values in one clip"},
      {"overdrawn", "Frames: 1000000 is larger than the data"},
      {"token-line", "token longer than 256 bytes"},
      {"name-line", "joint name longer than 256 bytes"},
      {"frame-line", "has more than 9 values"},
      {"deep", "nesting deeper than 256 levels"},
      {"wide", "more than 4096 joints"},
      {"pipe", "is not a regular file"},
  };
  const auto file = [&](const std::string& kind) { return in / ("dataset-1_hostile_" + kind + "_001.bvh"); };
  test::write_text(file("billions"), test::replace_once(tiny, "Frames: 3", "Frames: 3000000000"));
  test::write_text(file("overdrawn"), test::replace_once(tiny, "Frames: 3", "Frames: 1000000"));
  test::sparse_file(file("token-line"), "HIERARCHY\nROOT Hips\n{\nOFFSET " + mib, gb);
  test::sparse_file(file("name-line"), "HIERARCHY\nROOT " + mib, gb);
  std::string values;
  while (values.size() < mib.size()) values += "0 ";
  test::sparse_file(file("frame-line"), tiny.substr(0, tiny.find("Frame Time:")) + "Frame Time: 0.05\n" + values, gb);
  test::write_text(file("deep"), deep);
  test::write_text(file("wide"), wide);
  REQUIRE(::mkfifo(file("pipe").c_str(), 0644) == 0);  // without a writer, a blocking open would hang
  test::write_text(in / "dataset-1_walk_neutral_001.bvh", tiny);

  std::vector<fs::path> paths = {in};
  paths.push_back(file("pipe"));  // folders are searched for regular files only: name it
  const fs::path db = dir.path / "c.db";
  const test::CliRun r = test::run_cli(import_args(db, paths), dir.path / "import");
  CHECK(r.code == 1);
  CHECK(summary(r) == std::array<int, 3>{1, 0, static_cast<int>(cases.size())});
  for (const Case& c : cases) {
    CAPTURE(c.kind);
    const std::string head = "stylefill: " + file(c.kind).string() + ":";
    const auto at = r.err.find(head);
    REQUIRE_MESSAGE(at != std::string::npos, r.err);
    const std::string line = r.err.substr(at, r.err.find('\n', at) - at);
    CHECK_MESSAGE(line.find(c.says) != std::string::npos, line);
  }
  MESSAGE("import of the hostile files: peak RSS " << r.peak_rss_bytes / (1 << 20) << " MiB");
  CHECK(r.peak_rss_bytes < 200LL << 20);
  check_only_clips(db, {"walk/neutral/001"});
}
