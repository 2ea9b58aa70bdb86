#pragma once
// Running the stylefill binary from tests: blocking runs with captured output, and
// background runs that a test can signal (SIGINT, SIGKILL) mid-job.

#include <doctest/doctest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "support.hpp"

namespace stylefill::test {

// Shell-quotes a path or argument.
inline std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// A finished run: exit code (-1 if it did not exit normally), stdout, stderr.
struct CliRun {
  int code = -1;
  std::string out, err;
};

// Runs `stylefill ARGS` (already shell-quoted as needed) with stdin closed.
inline CliRun run_stylefill(const std::string& args) {
  static const TempDir io("cli-run");
  const fs::path out = io.path / "stdout", err = io.path / "stderr";
  const std::string cmd = shell_quote(STYLEFILL_BINARY) + " " + args + " >" + shell_quote(out.string()) + " 2>" +
                          shell_quote(err.string()) + " </dev/null";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// A background `stylefill ARGS...` with stdout/stderr sent to files.
class Background {
 public:
  Background(const std::vector<std::string>& args, const fs::path& log) {
    pid_ = ::fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      const std::string out = log.string() + ".out", err = log.string() + ".err";
      FILE* o = std::freopen(out.c_str(), "w", stdout);
      FILE* e = std::freopen(err.c_str(), "w", stderr);
      (void)o;
      (void)e;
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
  ~Background() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  void signal(int sig) { ::kill(pid_, sig); }
  // Exit code, or 128 + signal when killed.
  int wait() {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    reaped_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  bool running() {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      exit_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return false;
    }
    return true;
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int exit_ = -1;
};

}  // namespace stylefill::test
