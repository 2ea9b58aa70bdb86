// A damaged corpus or a hostile file system at the command line: truncated and
// corrupted files, a newer schema, read-only files and folders, a full disk. Every
// command ends with exit 1 and a message naming the file, or (readers) with output
// equal to the undamaged corpus's; the corpus is never changed by a refused command,
// and what a failed writer committed is whole.
#include <doctest/doctest.h>
#include <sys/mount.h>
#include <sys/stat.h>

#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "db_support.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

// The folder's entries (names only), to see that a refused command created nothing.
std::set<std::string> entries(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

// Nothing new beside `db` but what a read-only SQLite connection leaves on a WAL file:
// an empty DB-wal and DB-shm (it may not checkpoint, so it does not delete them).
void check_nothing_written_beside(const fs::path& db, const std::set<std::string>& before) {
  const std::string name = db.filename().string();
  for (const std::string& e : entries(db.parent_path())) {
    CAPTURE(e);
    if (before.count(e)) continue;
    CHECK((e == name + "-wal" || e == name + "-shm"));
    if (e == name + "-wal") CHECK(fs::file_size(db.parent_path() / e) == 0);
  }
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
  REQUIRE(out.good());
}

// A synth corpus filled by enhance (16 clips, WAL checkpointed into the file), the same
// before enhance (13 captured clips), a clip to import and the filled one's coverage.
struct Fixture {
  test::TempDir dir;
  fs::path db, captured, extra;
  std::string bytes, coverage;
  explicit Fixture(const std::string& tag) : dir(tag) {
    db = test::synth_corpus(dir.path, "filled.db");
    captured = dir.path / "captured.db";
    fs::copy_file(db, captured);
    REQUIRE(test::run_cli({"enhance", db.string(), "--quiet"}, dir.path / "fill").code == 0);
    fs::remove(dir.path / "filled.db.lock");
    extra = test::extra_clip(dir.path);
    bytes = test::slurp(db);
    const test::CliRun cov = test::run_cli({"coverage", db.string(), "--json"}, dir.path / "cov");
    REQUIRE(cov.code == 0);
    coverage = cov.out;
  }
};

// Runs every command on the damaged file `db` (alone in its folder) and checks that
// none changed it or left anything beside it; writers must fail naming it, readers
// must fail naming it or give the undamaged answer.
// An empty file is the exception: import may make it a corpus (as for a new path).
void run_all_on_damaged(const Fixture& fx, const fs::path& db, const std::vector<std::string>& writer_says) {
  const std::string bytes = test::slurp(db);
  const auto before = entries(db.parent_path());
  const fs::path log = fx.dir.path / "damaged";
  for (const auto& args : {std::vector<std::string>{"enhance", db.string(), "--quiet"}, test::synth_import_args(db, fx.extra)}) {
    CAPTURE(args[0]);
    if (bytes.empty() && args[0] == "import") continue;
    const test::CliRun r = test::run_cli(args, log);
    CHECK(r.code == 1);
    CHECK_MESSAGE(r.err.rfind("stylefill: " + db.string() + ": ", 0) == 0, r.err);
    CHECK_MESSAGE(std::any_of(writer_says.begin(), writer_says.end(),
                              [&](const std::string& w) { return r.err.find(w) != std::string::npos; }),
                  r.err);
  }
  const fs::path out = fx.dir.path / "damaged-out";
  fs::remove_all(out);
  const test::CliRun ex = test::run_cli({"export", db.string(), out.string()}, log);
  if (ex.code == 0) {
    const auto m = nlohmann::json::parse(test::slurp(out / "manifest.json"));
    CHECK(m["clip_count"] == 16);
    std::vector<std::string> hashes;
    for (const auto& c : m["clips"]) hashes.push_back(c["content_hash"]);
    std::sort(hashes.begin(), hashes.end());
    CHECK(hashes == test::all_content_hashes(fx.db));
  } else {
    CHECK(ex.code == 1);
    CHECK_MESSAGE(ex.err.find(db.string()) != std::string::npos, ex.err);
    CHECK(!fs::exists(out / "manifest.json"));
  }
  const test::CliRun cov = test::run_cli({"coverage", db.string(), "--json"}, log);
  if (cov.code == 0) {
    CHECK(cov.out == fx.coverage);
  } else {
    CHECK(cov.code == 1);
    CHECK(cov.err.find(db.string()) != std::string::npos);
  }
  CHECK(test::slurp(db) == bytes);
  check_nothing_written_beside(db, before);
}

// What the writers say of a damaged file: SQLite's first read or the quick_check
// they run before writing.
const std::vector<std::string> kDamaged = {"the corpus file is damaged: ", "integrity check failed: ",
                                           "not a stylefill corpus: "};

// The uid the read-only tests run stylefill as can drop root, or the test runs as
// that user already.
bool can_run_unprivileged() {
  if (::geteuid() != 0) return true;
  const auto child = test::run_in_child([] { return ::setgid(65534) == 0 && ::setuid(65534) == 0 ? 0 : 1; });
  if (child.code == 0) return true;
  std::cout << "[skipped] running as root without the right to switch to uid 65534, so permission bits "
               "cannot be made to hold\n";
  return false;
}

// Makes `path` belong to the unprivileged user when we are root (chown), so its
// permission bits are what that user meets.
void give_away(const fs::path& path) {
  if (::geteuid() == 0) REQUIRE(::chown(path.c_str(), test::unprivileged_uid(), test::unprivileged_uid()) == 0);
}

}  // namespace

TEST_CASE("damage: a truncated corpus is refused by enhance and import, naming it, and no command changes it") {
  Fixture fx("damage-trunc");
  const std::size_t size = fx.bytes.size();
  REQUIRE(size > 64 * 1024);
  // The file's page size (header offset 16; 1 means 65536): cuts inside a page meet the
  // whole-pages check, cuts at a page boundary (whole pages lost) meet quick_check.
  const std::size_t field = (static_cast<unsigned char>(fx.bytes[16]) << 8) | static_cast<unsigned char>(fx.bytes[17]);
  const std::size_t page = field == 1 ? 65536 : field;
  REQUIRE(size % page == 0);
  for (const std::size_t cut : {std::size_t{0}, std::size_t{100}, std::size_t{4096}, size / 2, size - 4096, size - 1,
                                page, size / page / 2 * page, size - page}) {
    CAPTURE(cut);
    const fs::path folder = fx.dir.path / ("cut-" + std::to_string(cut));
    fs::create_directories(folder);
    write_bytes(folder / "c.db", fx.bytes.substr(0, cut));
    run_all_on_damaged(fx, folder / "c.db", cut == 0 ? std::vector<std::string>{"the database is empty"} : kDamaged);
  }
}

TEST_CASE("damage: overwritten pages and a damaged clip are refused by name, and no command changes the file") {
  Fixture fx("damage-pages");
  const std::size_t size = fx.bytes.size();
  // The first, second, a middle and the next-to-last page, each overwritten whole (the
  // file's page size is at offset 16, 1 meaning 65536).
  const std::size_t field = (static_cast<unsigned char>(fx.bytes[16]) << 8) | static_cast<unsigned char>(fx.bytes[17]);
  const std::size_t page = field == 1 ? 65536 : field;
  REQUIRE(size % page == 0);
  REQUIRE(size / page >= 4);
  std::mt19937 rng(7);
  for (const std::size_t at : {std::size_t{0}, page, size / page / 2 * page, size - 2 * page}) {
    CAPTURE(at);
    std::string bad = fx.bytes;
    for (std::size_t i = at; i < at + page && i < bad.size(); ++i) bad[i] = static_cast<char>(rng());
    const fs::path folder = fx.dir.path / ("page-" + std::to_string(at));
    fs::create_directories(folder);
    write_bytes(folder / "c.db", bad);
    run_all_on_damaged(fx, folder / "c.db", kDamaged);
  }

  // Eight bytes inside a captured clip's frames: SQLite's structure is intact (the
  // writers' quick_check passes), the content hash is what catches it.
  const std::string blob = [&] {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open_v2(fx.db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    REQUIRE(sqlite3_prepare_v2(h, "SELECT frames FROM clips WHERE id = 1", -1, &st, nullptr) == SQLITE_OK);
    REQUIRE(sqlite3_step(st) == SQLITE_ROW);
    std::string b(static_cast<const char*>(sqlite3_column_blob(st, 0)), static_cast<std::size_t>(sqlite3_column_bytes(st, 0)));
    sqlite3_finalize(st);
    sqlite3_close(h);
    return b;
  }();
  const std::string probe = blob.substr(blob.size() / 2, 64);  // within one page
  const auto pos = fx.bytes.find(probe);
  REQUIRE(pos != std::string::npos);
  std::string bad = fx.bytes;
  for (std::size_t i = pos + 16; i < pos + 24; ++i) bad[i] = static_cast<char>(~bad[i]);
  const fs::path folder = fx.dir.path / "blob";
  fs::create_directories(folder);
  const fs::path db = folder / "c.db";
  write_bytes(db, bad);
  CHECK(test::sql_column(db, "PRAGMA quick_check") == std::vector<std::string>{"ok"});
  const auto before = entries(folder);
  const test::CliRun en = test::run_cli({"enhance", db.string(), "--regenerate", "--quiet"}, fx.dir.path / "blob");
  CHECK(en.code == 1);
  CHECK(en.err == "stylefill: " + db.string() + ": clip 1: stored frames do not match the content hash (the file is damaged)\n");
  const test::CliRun ex = test::run_cli({"export", db.string(), (fx.dir.path / "blob-out").string()}, fx.dir.path / "blob");
  CHECK(ex.code == 1);
  CHECK(ex.err.find("clip 1: stored frames do not match the content hash") != std::string::npos);
  CHECK(!fs::exists(fx.dir.path / "blob-out" / "manifest.json"));
  // The refused enhance wrote nothing (it took the lock, then failed loading clip 1).
  CHECK(test::slurp(db) == bad);
  fs::remove(folder / "c.db.lock");  // the writer took the lock before it met the damage
  check_nothing_written_beside(db, before);
}

TEST_CASE("damage: a corpus from a newer stylefill is refused by every command, untouched") {
  Fixture fx("damage-newer");
  const fs::path folder = fx.dir.path / "newer";
  fs::create_directories(folder);
  const fs::path db = folder / "c.db";
  fs::copy_file(fx.db, db);
  {
    sqlite3* h = nullptr;
    REQUIRE(sqlite3_open(db.c_str(), &h) == SQLITE_OK);
    REQUIRE(sqlite3_exec(h, "PRAGMA user_version = 4", nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(h);
  }
  const std::string bytes = test::slurp(db);
  const auto before = entries(folder);
  const std::string says = ": written by a newer stylefill: schema version 4, this build knows up to 3\n";
  for (const auto& args : {std::vector<std::string>{"enhance", db.string()}, test::synth_import_args(db, fx.extra),
                           std::vector<std::string>{"export", db.string(), (fx.dir.path / "newer-out").string()},
                           std::vector<std::string>{"coverage", db.string()},
                           std::vector<std::string>{"plan", db.string()}}) {
    CAPTURE(args[0]);
    const test::CliRun r = test::run_cli(args, fx.dir.path / "newer");
    CHECK(r.code == 1);
    CHECK(r.err == "stylefill: " + db.string() + says);
    CHECK(r.out.empty());
  }
  CHECK(test::slurp(db) == bytes);
  check_nothing_written_beside(db, before);
  CHECK(!fs::exists(fx.dir.path / "newer-out" / "manifest.json"));
}

TEST_CASE("damage: a read-only corpus file and a read-only folder refuse writers with a clear message and still serve readers") {
  if (!can_run_unprivileged()) return;
  Fixture fx("damage-ro");
  // Root ignores permission bits, so stylefill runs as nobody (uid 65534) when the
  // tests run as root; the files it may write belong to that user.
  const test::RunOptions as_user{{}, std::nullopt, test::unprivileged_uid()};
  ::chmod(fx.dir.path.c_str(), 0755);
  const fs::path writable = fx.dir.path / "writable";
  fs::create_directories(writable);
  give_away(writable);

  // The file is read-only, its folder writable.
  const fs::path ro_file = fx.dir.path / "ro-file";
  fs::create_directories(ro_file);
  give_away(ro_file);
  const fs::path a = ro_file / "c.db";
  fs::copy_file(fx.db, a);
  REQUIRE(::chmod(a.c_str(), 0444) == 0);
  // The folder is read-only, the file writable.
  const fs::path ro_dir = fx.dir.path / "ro-dir";
  fs::create_directories(ro_dir);
  const fs::path b = ro_dir / "c.db";
  fs::copy_file(fx.db, b);
  give_away(b);
  REQUIRE(::chmod(ro_dir.c_str(), 0555) == 0);

  struct Case {
    fs::path db;
    std::string writers_say;
  };
  const Case cases[] = {
      {a, "stylefill: " + a.string() + ": the corpus file is read-only for this user; this command needs to write it\n"},
      {b, "stylefill: " + b.string() + ": the folder " + ro_dir.string() +
              " is not writable, and writing a corpus needs its -wal and -shm files beside it\n"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.db.string());
    const auto before = entries(c.db.parent_path());
    for (const auto& args : {std::vector<std::string>{"enhance", c.db.string(), "--regenerate", "--quiet"},
                             test::synth_import_args(c.db, fx.extra)}) {
      CAPTURE(args[0]);
      const test::CliRun r = test::run_cli(args, writable / "log", as_user);
      CHECK(r.code == 1);
      CHECK(r.err == c.writers_say);
    }
    CHECK(test::slurp(c.db) == fx.bytes);
    // Readers work: a read-only folder cannot hold the -shm file, so the corpus is
    // read as an immutable file (nothing waits in a -wal).
    const fs::path out = writable / ("out-" + c.db.parent_path().filename().string());
    const test::CliRun ex = test::run_cli({"export", c.db.string(), out.string()}, writable / "log", as_user);
    CHECK_MESSAGE(ex.code == 0, ex.err);
    CHECK(nlohmann::json::parse(test::slurp(out / "manifest.json"))["clip_count"] == 16);
    const test::CliRun cov = test::run_cli({"coverage", c.db.string(), "--json"}, writable / "log", as_user);
    CHECK(cov.code == 0);
    CHECK(cov.out == fx.coverage);
    CHECK(test::slurp(c.db) == fx.bytes);
    if (c.db == b) CHECK(entries(ro_dir) == before);
  }
  // A read-only folder whose corpus has committed changes still in its -wal: reading
  // the file alone would miss them, so readers refuse.
  REQUIRE(::chmod(ro_dir.c_str(), 0755) == 0);
  fs::remove(b);
  const fs::path pending = writable / "pending.db";
  test::synth_corpus(writable, "pending.db");
  const test::CliRun killed = test::run_cli({"enhance", pending.string(), "--quiet"}, writable / "killed",
                                            {test::test_hook_env("kill-after-clip:1")});
  REQUIRE(killed.code == 128 + SIGKILL);
  REQUIRE(fs::file_size(writable / "pending.db-wal") > 0);
  fs::copy_file(pending, b);
  fs::copy_file(writable / "pending.db-wal", ro_dir / "c.db-wal");
  REQUIRE(::chmod(ro_dir.c_str(), 0555) == 0);
  const test::CliRun ex = test::run_cli({"export", b.string(), (writable / "out-pending").string()}, writable / "log", as_user);
  CHECK(ex.code == 1);
  CHECK(ex.err.find("has committed changes still in " + b.string() + "-wal") != std::string::npos);
  REQUIRE(::chmod(ro_dir.c_str(), 0755) == 0);  // so that TempDir can remove it
}

namespace {

// After a writer failed for lack of space: the corpus is consistent, holds every clip
// it held before, and the generated clips it gained are whole clips of the run that
// fills it (`reference`); a rerun with room completes it to exactly that.
void check_after_full_disk(const fs::path& db, const fs::path& before, const std::vector<std::string>& reference,
                           const fs::path& log) {
  test::check_corpus_consistent(db, /*settled=*/false);
  const auto now = test::all_content_hashes(db), was = test::all_content_hashes(before);
  CHECK(std::includes(now.begin(), now.end(), was.begin(), was.end()));
  CHECK(std::includes(reference.begin(), reference.end(), now.begin(), now.end()));
  CHECK(now.size() < reference.size());
  const test::CliRun rerun = test::run_cli({"enhance", db.string(), "--quiet"}, log);
  CHECK_MESSAGE(rerun.code == 0, rerun.err);
  CHECK(test::all_content_hashes(db) == reference);
  test::check_corpus_consistent(db);
}

// An export that failed for lack of space left no manifest and no temporary file, and
// every clip file in it is complete (the same bytes as in an export with room).
// A failed export into a new folder never creates it, and leaves no staging folder.
void check_failed_export(const fs::path& out) {
  CHECK(!fs::exists(out));
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    CHECK(e.path().filename().string().find(".stylefill-export-") == std::string::npos);
}

// A tmpfs of `bytes` mounted on `dir` for the test's lifetime (root with CAP_SYS_ADMIN
// only), unmounted lazily so that nothing can keep it.
struct SmallDisk {
  fs::path dir;
  bool mounted = false;
  SmallDisk(fs::path where, std::size_t bytes) : dir(std::move(where)) {
    fs::create_directories(dir);
    mounted = ::mount("tmpfs", dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, ("size=" + std::to_string(bytes)).c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted) ::umount2(dir.c_str(), MNT_DETACH);
  }
  // Fills the disk to leave about `room` bytes free, with a file `filler`.
  void leave_free(std::size_t room) const {
    const auto space = fs::space(dir);
    REQUIRE(space.available > room);
    std::ofstream f(dir / "filler", std::ios::binary | std::ios::app);
    const std::string block(4096, 'f');
    for (std::uintmax_t n = 0; n + room < space.available; n += block.size()) f << block;
    f.close();
  }
  void make_room() const { fs::remove(dir / "filler"); }
};

}  // namespace

TEST_CASE("damage: a file-size limit (RLIMIT_FSIZE) fails enhance, import and export with the reason, keeps what was committed whole, and a rerun completes") {
  Fixture fx("damage-fsize");
  const auto reference = test::all_content_hashes(fx.db);
  REQUIRE(reference.size() == 16);
  // enhance: the WAL may grow to 150 KiB, room for one or two of the three clips.
  const fs::path db = fx.dir.path / "enhance.db";
  fs::copy_file(fx.captured, db);
  const test::CliRun en = test::run_cli({"enhance", db.string(), "--quiet"}, fx.dir.path / "enhance",
                                        {{}, 150 * 1024, std::nullopt});
  CHECK(en.code == 1);
  CHECK_MESSAGE(en.err.rfind("stylefill: " + db.string() + ": ", 0) == 0, en.err);
  CHECK_MESSAGE(en.err.find("disk I/O error (writing") != std::string::npos, en.err);
  check_after_full_disk(db, fx.captured, reference, fx.dir.path / "enhance-rerun");

  // import: a 40 KiB WAL cannot hold the new clip; nothing of it is stored. (Below
  // 32 KiB not even the -shm file fits, and every command fails as it opens.)
  const fs::path idb = fx.dir.path / "import.db";
  fs::copy_file(fx.db, idb);
  const std::string ibytes = test::slurp(idb);
  const test::CliRun imp = test::run_cli(test::synth_import_args(idb, fx.extra), fx.dir.path / "import", {{}, 40 * 1024, std::nullopt});
  CHECK(imp.code == 1);
  CHECK_MESSAGE(imp.err.find("disk I/O error (writing") != std::string::npos, imp.err);
  CHECK(test::all_content_hashes(idb) == reference);
  CHECK(test::slurp(idb) == ibytes);
  test::check_corpus_consistent(idb);

  // export: no clip file fits in 33 KiB (the -shm file of 32 KiB still does).
  const fs::path good = fx.dir.path / "good-out", out = fx.dir.path / "small-out";
  REQUIRE(test::run_cli({"export", fx.db.string(), good.string()}, fx.dir.path / "good").code == 0);
  for (const auto& e : fs::recursive_directory_iterator(good))
    if (e.is_regular_file() && e.path().extension() == ".bvh") REQUIRE(e.file_size() > 33 * 1024);
  const test::CliRun ex = test::run_cli({"export", fx.db.string(), out.string()}, fx.dir.path / "export", {{}, 33 * 1024, std::nullopt});
  CHECK(ex.code == 1);
  CHECK_MESSAGE(ex.err.find("write failed: File too large") != std::string::npos, ex.err);
  CHECK(ex.err.find(out.string() + " was left as it was") != std::string::npos);
  check_failed_export(out);
}

TEST_CASE("damage: a full disk (a small tmpfs) fails enhance, import and export with the reason, keeps what was committed whole, and a rerun completes") {
  Fixture fx("damage-full");
  SmallDisk disk(fx.dir.path / "small", 8u << 20);
  if (!disk.mounted) {
    std::cout << "[skipped] cannot mount a tmpfs here (needs root with CAP_SYS_ADMIN); the RLIMIT_FSIZE test "
                 "covers the same failures\n";
    return;
  }
  const auto reference = test::all_content_hashes(fx.db);
  // enhance with room for about one clip.
  const fs::path db = disk.dir / "enhance.db";
  fs::copy_file(fx.captured, db);
  disk.leave_free(120 * 1024);
  const test::CliRun en = test::run_cli({"enhance", db.string(), "--quiet"}, fx.dir.path / "enhance");
  CHECK(en.code == 1);
  CHECK_MESSAGE(en.err.rfind("stylefill: " + db.string() + ": ", 0) == 0, en.err);
  CHECK_MESSAGE(en.err.find("database or disk is full") != std::string::npos, en.err);
  disk.make_room();
  check_after_full_disk(db, fx.captured, reference, fx.dir.path / "enhance-rerun");
  fs::remove(db);
  fs::remove(disk.dir / "enhance.db.lock");

  // import with almost no room.
  const fs::path idb = disk.dir / "import.db";
  fs::copy_file(fx.db, idb);
  const std::string ibytes = test::slurp(idb);
  disk.leave_free(8 * 1024);
  const test::CliRun imp = test::run_cli(test::synth_import_args(idb, fx.extra), fx.dir.path / "import");
  CHECK(imp.code == 1);
  CHECK_MESSAGE((imp.err.find("database or disk is full") != std::string::npos ||
                 imp.err.find("No space left on device") != std::string::npos),
                imp.err);
  disk.make_room();
  CHECK(test::all_content_hashes(idb) == reference);
  CHECK(test::slurp(idb) == ibytes);
  test::check_corpus_consistent(idb);
  fs::remove(idb);

  // export with room for a file or two.
  const fs::path out = disk.dir / "out";
  disk.leave_free(150 * 1024);
  const test::CliRun ex = test::run_cli({"export", fx.db.string(), out.string()}, fx.dir.path / "export");
  CHECK(ex.code == 1);
  CHECK_MESSAGE(ex.err.find("No space left on device") != std::string::npos, ex.err);
  CHECK(ex.err.find(out.string() + " was left as it was") != std::string::npos);
  check_failed_export(out);
}
