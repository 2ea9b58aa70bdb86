#pragma once
// Running the stylefill binary from tests: blocking runs with captured output, and
// background runs that a test can signal (SIGINT, SIGKILL, SIGSTOP) mid-job. A run
// can get extra environment variables, a file-size limit (RLIMIT_FSIZE, with SIGXFSZ
// ignored so writes fail with EFBIG), or run as an unprivileged user (so that
// permission bits hold even when the tests run as root), and reports its peak RSS.

#include <doctest/doctest.h>
#include <grp.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "support.hpp"

namespace stylefill::test {

// Shell-quotes a path or argument.
inline std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// How a child is started.
struct RunOptions {
  std::vector<std::string> env;               // "NAME=value" added to the environment
  std::optional<rlim_t> max_file_bytes;       // RLIMIT_FSIZE
  std::optional<uid_t> uid;                   // setgid/setuid to this id (root only)
};

// The environment that arms a test hook of the binary (README, Tests): the hook, and
// STYLEFILL_TEST_MODE=1, without which the binary ignores it.
inline std::vector<std::string> test_hook_env(const std::string& hook) {
  return {"STYLEFILL_TEST_MODE=1", "STYLEFILL_TEST_HOOK=" + hook};
}

// The uid the permission tests run their children as: nobody when the tests run as
// root (root ignores permission bits), else the current user.
inline uid_t unprivileged_uid() { return ::geteuid() == 0 ? 65534 : ::geteuid(); }

// A background `stylefill ARGS...` with stdout/stderr sent to LOG.out and LOG.err.
class Background {
 public:
  Background(const std::vector<std::string>& args, const fs::path& log, const RunOptions& opts = {}) {
    std::fflush(nullptr);  // or the child would write out what the parent had buffered
    pid_ = ::fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      const std::string out = log.string() + ".out", err = log.string() + ".err";
      FILE* o = std::freopen(out.c_str(), "w", stdout);
      FILE* e = std::freopen(err.c_str(), "w", stderr);
      (void)o;
      (void)e;
      std::FILE* in = std::freopen("/dev/null", "r", stdin);
      (void)in;
      for (const std::string& kv : opts.env) ::putenv(::strdup(kv.c_str()));
      if (opts.max_file_bytes) {
        ::signal(SIGXFSZ, SIG_IGN);  // exec keeps an ignored disposition
        const rlimit lim{*opts.max_file_bytes, *opts.max_file_bytes};
        if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(125);
      }
      if (opts.uid && *opts.uid != ::geteuid()) {
        if (::setgroups(0, nullptr) != 0 || ::setgid(*opts.uid) != 0 || ::setuid(*opts.uid) != 0) ::_exit(126);
      }
      std::vector<char*> argv;
      std::string bin = STYLEFILL_BINARY;
      argv.push_back(bin.data());
      std::vector<std::string> copy = args;
      for (auto& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(bin.c_str(), argv.data());
      ::_exit(127);
    }
  }
  Background(const Background&) = delete;
  Background& operator=(const Background&) = delete;
  ~Background() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  pid_t pid() const { return pid_; }
  void signal(int sig) { ::kill(pid_, sig); }
  // Exit code, or 128 + signal when killed.
  int wait() {
    if (!reaped_) reap(0);
    return exit_;
  }
  bool running() {
    if (reaped_) return false;
    return !reap(WNOHANG);
  }
  // Waits at most `limit` for the child to end; a child still running after it is
  // killed and the test fails: a hang detector, not a timing assertion.
  int wait_or_kill(std::chrono::seconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (running() && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (running()) {
      signal(SIGKILL);
      wait();
      FAIL("stylefill still ran after " << limit.count() << " s (it hangs)");
    }
    return exit_;
  }
  // Waits until the child stops itself (SIGSTOP, e.g. STYLEFILL_TEST_HOOK=stop-after-clip:N);
  // false when it ended instead.
  bool wait_stopped() {
    int status = 0;
    rusage ru{};
    const pid_t r = ::wait4(pid_, &status, WUNTRACED, &ru);
    if (r == pid_ && WIFSTOPPED(status)) return true;
    if (r == pid_) {
      reaped_ = true;
      exit_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      max_rss_kib_ = ru.ru_maxrss;
    }
    return false;
  }
  void resume() { ::kill(pid_, SIGCONT); }
  // Peak resident set of the child in bytes (after it was reaped).
  long long peak_rss_bytes() const { return max_rss_kib_ * 1024; }

 private:
  bool reap(int flags) {
    int status = 0;
    rusage ru{};
    const pid_t r = ::wait4(pid_, &status, flags, &ru);
    if (r != pid_) return false;
    reaped_ = true;
    exit_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    max_rss_kib_ = ru.ru_maxrss;
    return true;
  }

  pid_t pid_ = -1;
  bool reaped_ = false;
  int exit_ = -1;
  long long max_rss_kib_ = 0;
};

// Runs `body` in a forked child (the test process's own code, no exec) and reports
// its exit code (or 128 + signal) and peak RSS: for measuring what one library call
// allocates. `body` must not use doctest assertions; its return value is the exit code.
struct ChildResult {
  int code = -1;
  long long peak_rss_bytes = 0;
};
template <class Body>
ChildResult run_in_child(Body body) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) ::_exit(body());
  int status = 0;
  rusage ru{};
  REQUIRE(::wait4(pid, &status, 0, &ru) == pid);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), ru.ru_maxrss * 1024LL};
}

// A file of `size` bytes that starts with `head`; the rest is a hole, which reads as
// zero bytes and takes no disk space.
inline void sparse_file(const fs::path& path, const std::string& head, std::uintmax_t size) {
  {
    std::ofstream out(path, std::ios::binary);
    out << head;
    REQUIRE(out.good());
  }
  fs::resize_file(path, size);
}

// A finished run's exit code and output.
struct CliRun {
  int code = -1;
  std::string out, err;
  long long peak_rss_bytes = 0;
};

// Runs `stylefill ARGS...` to completion; LOG names the files the output goes to.
inline CliRun run_cli(const std::vector<std::string>& args, const fs::path& log, const RunOptions& opts = {}) {
  Background bg(args, log, opts);
  CliRun r;
  r.code = bg.wait_or_kill(std::chrono::seconds(300));
  r.peak_rss_bytes = bg.peak_rss_bytes();
  std::ifstream o(log.string() + ".out", std::ios::binary), e(log.string() + ".err", std::ios::binary);
  r.out.assign(std::istreambuf_iterator<char>(o), {});
  r.err.assign(std::istreambuf_iterator<char>(e), {});
  return r;
}

// DIR/bvh written by `stylefill synth` and DIR/NAME imported from it: 13 captured
// clips (walk, wave, squat in neutral, proud, tired, angry; kick neutral only), so
// `enhance` has 3 cells (3 clips) to fill.
inline fs::path synth_corpus(const fs::path& dir, const std::string& name = "c.db") {
  const CliRun synth = run_cli({"synth", (dir / "bvh").string()}, dir / "synth");
  REQUIRE_MESSAGE(synth.code == 0, synth.err);
  const fs::path db = dir / name;
  const CliRun imp = run_cli({"import", db.string(), (dir / "bvh").string(), "--name-template", "{action}_{style}_{take}.bvh"},
                             dir / "synth-import");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  return db;
}

// `stylefill import DB FILE` with the name template of synth_corpus.
inline std::vector<std::string> synth_import_args(const fs::path& db, const fs::path& file) {
  return {"import", db.string(), file.string(), "--name-template", "{action}_{style}_{take}.bvh"};
}

// One more captured clip for a synth corpus: DIR/extra/walk_proud_002.bvh (a second
// proud take of walk; 2 s). Importing it is not neutral to enhance: proud's style
// database gains a pair, so the proud fills come out otherwise after it (and only they).
inline fs::path extra_clip(const fs::path& dir) {
  const CliRun synth = run_cli({"synth", (dir / "other").string(), "--seconds", "2"}, dir / "synth-other");
  REQUIRE_MESSAGE(synth.code == 0, synth.err);
  const fs::path clip = dir / "extra" / "walk_proud_002.bvh";
  fs::create_directories(clip.parent_path());
  fs::copy_file(dir / "other" / "walk_proud_001.bvh", clip);
  return clip;
}

// DIR/bandai.db: the 174 real Bandai-Namco clips imported (neutral style "normal") and
// filled by `enhance` with the default settings (126 generated clips in 84 cells).
// nullopt, after bandai_dir()'s skip message, when the data is absent.
inline std::optional<fs::path> filled_bandai_corpus(const fs::path& dir) {
  const auto data = bandai_dir();
  if (!data) return std::nullopt;
  const fs::path db = dir / "bandai.db";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"import", db.string(), data->string(), "--name-template",
                                 "dataset-1_{action}_{style}_{take}.bvh", "--neutral", "normal"},
        {"enhance", db.string(), "--quiet"}}) {
    const CliRun r = run_cli(args, dir / "bandai-log");
    REQUIRE_MESSAGE(r.code == 0, args[0] << ": " << r.err);
  }
  return db;
}

}  // namespace stylefill::test
