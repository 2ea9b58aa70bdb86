// A sharded fill on a real single-node Slurm cluster (scripts/slurm/cluster-start):
// submit-enhance runs Bandai-1 as a 4-task job array plus a dependent merge, and the
// corpus ends with the single run's ids, takes, hashes and provenance; a task killed
// mid-shard cancels the merge, and rerunning that one task, then the merge, gives the
// same bytes. Skips without Slurm unless STYLEFILL_REQUIRE_SLURM=1 (set by .ci/run).
#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdlib>
#include <iostream>

#include "cli_support.hpp"
#include "enhance_support.hpp"

namespace {

const std::string kScripts = STYLEFILL_SOURCE_DIR "/scripts/slurm";

bool on_path(const std::string& cmd) { return std::system(("command -v " + cmd + " > /dev/null 2>&1").c_str()) == 0; }

// True when a cluster can be started here; else reports a skip (or fails when required).
bool slurm_available() {
  std::string missing;
  for (const char* cmd : {"munged", "slurmctld", "slurmd", "sbatch", "scontrol"})
    if (!on_path(cmd)) missing += std::string(missing.empty() ? "" : ", ") + cmd;
  if (::geteuid() != 0) missing += std::string(missing.empty() ? "" : ", ") + "root (SlurmUser=root)";
  if (missing.empty()) return true;
  const char* req = std::getenv("STYLEFILL_REQUIRE_SLURM");
  if (req && std::string(req) == "1") FAIL("STYLEFILL_REQUIRE_SLURM=1 but Slurm cannot run here: missing " << missing);
  std::cout << "[skipped] Slurm test: missing " << missing << " (scripts/install-deps.sh --slurm, run as root)\n";
  return false;
}

// Runs a shell command line; its exit code, with stdout and stderr in LOG.
int shell(const std::string& line, const fs::path& log) {
  const int rc = std::system(("( " + line + " ) > " + test::shell_quote(log.string()) + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

// A cluster of its own (free ports, its own folder), stopped with every daemon it started.
struct Cluster {
  fs::path dir;
  std::string env;  // "SLURM_CONF=... STYLEFILL=..." for the command lines
  explicit Cluster(const fs::path& d) : dir(d) {
    const fs::path log = dir.string() + ".start.log";
    const int rc = shell(kScripts + "/cluster-start " + test::shell_quote(dir.string()), log);
    if (rc != 0) stop();  // the destructor does not run when the constructor fails
    REQUIRE_MESSAGE(rc == 0, test::slurp(log));
    env = "SLURM_CONF=" + test::shell_quote((dir / "slurm.conf").string()) +
          " STYLEFILL=" + test::shell_quote(STYLEFILL_BINARY);
  }
  ~Cluster() { stop(); }
  void stop() { (void)shell(kScripts + "/cluster-stop " + test::shell_quote(dir.string()), dir.string() + ".stop.log"); }
};

// Bandai-1 in `db`, and the same filled by one plain enhance --threads 2 in `single`.
bool bandai_pair(const fs::path& db, const fs::path& single, const fs::path& logs) {
  if (!import_bandai(db)) return false;
  fs::copy_file(db, single);
  const auto one = test::run_cli({"enhance", single.string(), "--threads", "2", "--quiet"}, logs / "single");
  REQUIRE_MESSAGE(one.code == 0, one.err);
  return true;
}

}  // namespace

TEST_CASE("slurm (Bandai): a 4-task job array and a dependent merge give the single run's bytes") {
  if (!slurm_available()) return;
  test::TempDir dir("slurm-fill");
  const fs::path db = dir.path / "c.db", single = dir.path / "single.db";
  if (!bandai_pair(db, single, dir.path)) return;
  Cluster cluster(dir.path / "cluster");
  const fs::path log = dir.path / "submit.log";
  const int rc = shell(cluster.env + " " + kScripts + "/submit-enhance " + test::shell_quote(db.string()) + " 4 --wait", log);
  INFO(test::slurp(log));
  REQUIRE(rc == 0);
  for (int k = 1; k <= 4; ++k) {
    const fs::path shard = dir.path / "c.db.shards" / ("shard-" + std::to_string(k) + "-of-4.db");
    CHECK(fs::exists(shard));
    CHECK(test::slurp(dir.path / "c.db.shards" / "logs" / ("enhance-" + std::to_string(k) + ".log")).find("shard " + std::to_string(k) + "/4: wrote") != std::string::npos);
  }
  CHECK(test::slurp(dir.path / "c.db.shards" / "logs" / "merge.log").find("merged 4 shards, wrote 126 clips") != std::string::npos);
  CHECK(fill_fingerprint(db) == fill_fingerprint(single));
  test::check_corpus_consistent(db);
  // The shards read a snapshot out of WAL mode, with the corpus's clips and ids.
  const fs::path snapshot = dir.path / "c.db.shards" / "corpus-snapshot.db";
  CHECK(test::sql_column(snapshot, "PRAGMA journal_mode") == std::vector<std::string>{"delete"});
  CHECK(test::sql_count(snapshot, "SELECT count(*) FROM clips") == 174);
}

TEST_CASE("slurm (Bandai): a task killed mid-shard cancels the merge, rerunning that task and the merge gives the single run's bytes") {
  if (!slurm_available()) return;
  test::TempDir dir("slurm-kill");
  const fs::path db = dir.path / "c.db", single = dir.path / "single.db";
  if (!bandai_pair(db, single, dir.path)) return;
  Cluster cluster(dir.path / "cluster");
  const std::string before = test::slurp(db);
  // Task 2 SIGKILLs itself after its 5th clip (the test hook, confined to shard 2).
  const std::string hook = "STYLEFILL_TEST_MODE=1 STYLEFILL_TEST_HOOK=kill-after-clip:5 STYLEFILL_TEST_HOOK_SHARD=2";
  const fs::path log = dir.path / "submit.log";
  const int rc = shell(cluster.env + " " + hook + " " + kScripts + "/submit-enhance " + test::shell_quote(db.string()) +
                           " 4 --wait",
                       log);
  const std::string said = test::slurp(log);
  INFO(said);
  CHECK(rc == 1);
  CHECK(said.find("CANCELLED") != std::string::npos);  // the merge never ran
  const fs::path shards = dir.path / "c.db.shards";
  CHECK_FALSE(fs::exists(shards / "shard-2-of-4.db"));
  for (int k : {1, 3, 4}) CHECK(fs::exists(shards / ("shard-" + std::to_string(k) + "-of-4.db")));
  CHECK(test::slurp(db) == before);  // nothing was written

  auto temporary_files = [&] {
    int n = 0;
    for (const auto& e : fs::directory_iterator(shards)) n += e.path().filename().string().find(".stylefill-tmp-") != std::string::npos;
    return n;
  };
  CHECK(temporary_files() == 1);  // what the killed task had written

  // The rerun: that one task, then the merge, as the README says.
  const std::string job_env = cluster.env + " STYLEFILL_DB=" + test::shell_quote(db.string()) +
                              " STYLEFILL_SNAPSHOT=" + test::shell_quote((shards / "corpus-snapshot.db").string()) +
                              " STYLEFILL_SHARDS=" + test::shell_quote(shards.string()) + " STYLEFILL_SHARD_COUNT=4";
  REQUIRE(shell(job_env + " sbatch --wait --array=2 --output=" + test::shell_quote((shards / "logs" / "rerun-2.log").string()) +
                    " " + kScripts + "/enhance-array.sbatch",
                dir.path / "rerun.log") == 0);
  CHECK(fs::exists(shards / "shard-2-of-4.db"));
  CHECK(temporary_files() == 0);  // the killed task's went with the rerun's commit
  REQUIRE(shell(job_env + " sbatch --wait --output=" + test::shell_quote((shards / "logs" / "merge.log").string()) + " " +
                    kScripts + "/merge.sbatch",
                dir.path / "merge.log") == 0);
  CHECK(test::slurp(shards / "logs" / "merge.log").find("merged 4 shards, wrote 126 clips") != std::string::npos);
  CHECK(fill_fingerprint(db) == fill_fingerprint(single));
  test::check_corpus_consistent(db);
}
