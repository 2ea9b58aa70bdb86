// The same bytes on every x86-64 CPU (README, Determinism). Each corpus is made and
// filled, with every method, on several CPUs: natively at 1 and 2 threads, natively
// with glibc's AVX and FMA code paths turned off, and under qemu-user as a Westmere
// (SSE4.2, no AVX) and a Haswell (AVX2 + FMA). Every run must write the same clips,
// hashes and provenance (all but its volatile part). The native fill's content hashes
// must also match tests/data/determinism.json, recorded on another machine, so a CI
// runner of any CPU checks itself against it. The qemu runs skip without qemu-user
// unless STYLEFILL_REQUIRE_QEMU=1 (set by .ci/run).
#include <doctest/doctest.h>

#include <cstdlib>
#include <functional>
#include <fstream>
#include <iostream>
#include <map>

#include "cli_support.hpp"
#include "enhance_support.hpp"
#include "stylefill/base/sha256.hpp"
#include "stylefill/enhance/staleness.hpp"

// Named, not anonymous: the ASan build compiles the tests as unity batches.
namespace cross_cpu {

// A way to run the binary: a command prefix (environment, emulator).
struct Cpu {
  std::string name, prefix;
};

const Cpu kNative{"native", ""};
const Cpu kNoFma{"native without AVX/FMA in glibc", "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F,-AVX "};

int cpu_shell(const std::string& line, const fs::path& log) {
  const int rc = std::system(("( " + line + " ) > " + test::shell_quote(log.string()) + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

// The emulated CPUs, or none after a skip message (a failure when qemu is required).
std::vector<Cpu> emulated_cpus(const fs::path& dir) {
  std::vector<Cpu> cpus;
  for (const char* model : {"Westmere", "Haswell"})
    if (cpu_shell(std::string("qemu-x86_64 -cpu ") + model + " /bin/true", dir / "qemu-probe") == 0)
      cpus.push_back({std::string("qemu ") + model, std::string("qemu-x86_64 -cpu ") + model + " "});
  if (cpus.size() == 2) return cpus;
  const char* req = std::getenv("STYLEFILL_REQUIRE_QEMU");
  if (req && std::string(req) == "1")
    FAIL("STYLEFILL_REQUIRE_QEMU=1 but qemu-x86_64 cannot run Westmere and Haswell: " << test::slurp(dir / "qemu-probe"));
  std::cout << "[skipped] cross-CPU runs: qemu-x86_64 not found (scripts/install-deps.sh installs qemu-user)\n";
  return {};
}

// `stylefill ARGS...` on a CPU; fails the test with the output on a non-zero exit.
void run_on(const Cpu& cpu, const std::vector<std::string>& args, const fs::path& log) {
  std::string line = cpu.prefix + test::shell_quote(STYLEFILL_BINARY);
  for (const std::string& a : args) line += " " + test::shell_quote(a);
  const int rc = cpu_shell(line, log);
  REQUIRE_MESSAGE(rc == 0, cpu.name << ": stylefill " << args[0] << " exited " << rc << ":\n" << test::slurp(log));
}

// One fill of the test: a method, and the cells it fills.
struct Fill {
  std::string method;
  std::vector<std::string> cells;  // --actions/--styles arguments; empty: every missing cell
};

// SHA-256 of the generated clips' "name hash" lines in name order: what the recorded
// digests pin (provenance names the tool's commit, so it is compared between runs only).
std::string content_digest(const fs::path& db) {
  Sha256 h;
  for (const std::string& line :
       test::sql_column(db, "SELECT name || ' ' || hash FROM clips WHERE origin = 'generated' ORDER BY name"))
    h.update(line + "\n");
  return h.hex();
}

const fs::path kDigests = fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "data" / "determinism.json";

// Checks a corpus kind's native digests against the recorded ones. With
// STYLEFILL_WRITE_DIGESTS=1 it records them instead (after a change that is meant to
// change the output).
void check_recorded(const std::string& corpus, const std::map<std::string, std::string>& digests) {
  nlohmann::json all = nlohmann::json::parse(test::slurp(kDigests));
  const int recorded_engine = all[corpus].value("fill_engine", 0);
  const char* write = std::getenv("STYLEFILL_WRITE_DIGESTS");
  if (write && std::string(write) == "1") {
    // Other bytes for the same inputs make every stored fill stale: the engine version
    // provenance records (enhance/staleness.hpp) must rise with them.
    bool changed = false;
    for (const auto& [method, d] : digests) changed |= all[corpus].value(method, "") != d;
    REQUIRE_MESSAGE((!changed || enhance::kFillEngine > recorded_engine),
                    "the digests change: raise enhance::kFillEngine (now " << enhance::kFillEngine
                                                                          << ") so that fills made before read as stale");
    for (const auto& [method, d] : digests) all[corpus][method] = d;
    all[corpus]["fill_engine"] = enhance::kFillEngine;
    std::ofstream(kDigests) << all.dump(2) << "\n";
    MESSAGE("recorded " << corpus << "'s digests in " << kDigests.string());
    return;
  }
  CHECK_MESSAGE(recorded_engine == enhance::kFillEngine,
                "tests/data/determinism.json's digests are of fill engine " << recorded_engine << ", the tool's is "
                                                                              << enhance::kFillEngine);
  for (const auto& [method, d] : digests)
    CHECK_MESSAGE(all[corpus].value(method, "") == d,
                  corpus << " " << method << ": this machine wrote " << d << ", tests/data/determinism.json has "
                         << all[corpus].value(method, "(none)")
                         << ". If the change is meant to change the output, raise enhance::kFillEngine and rerun with "
                            "STYLEFILL_WRITE_DIGESTS=1.");
}

// Makes the corpus on CPU (PREPARE runs there), fills it with each Fill at `threads`,
// and returns each method's fingerprint (fill_fingerprint: ids, hashes, provenance).
using Prepare = std::function<void(const Cpu&, const fs::path& db, const fs::path& dir)>;
std::map<std::string, std::vector<std::string>> fill_all(const Cpu& cpu, const Prepare& prepare, const std::vector<Fill>& fills,
                                                         int threads, const fs::path& dir, std::map<std::string, std::string>* digests = nullptr) {
  fs::create_directories(dir);
  const fs::path fresh = dir / "fresh.db";
  prepare(cpu, fresh, dir);
  std::map<std::string, std::vector<std::string>> out;
  for (const Fill& f : fills) {
    const fs::path db = dir / (f.method + ".db");
    fs::copy_file(fresh, db);
    std::vector<std::string> args = {"enhance", db.string(), "--quiet", "--no-cache", "--method", f.method, "--threads",
                                     std::to_string(threads)};
    args.insert(args.end(), f.cells.begin(), f.cells.end());
    run_on(cpu, args, dir / (f.method + ".log"));
    out[f.method] = fill_fingerprint(db);
    REQUIRE_MESSAGE(!test::sql_column(db, "SELECT name FROM clips WHERE origin = 'generated'").empty(), f.method << " wrote nothing");
    if (digests) (*digests)[f.method] = content_digest(db);
  }
  return out;
}

// Every CPU's fill of every method gives the first CPU's fingerprints.
void check_same_everywhere(const std::vector<Cpu>& cpus, const Prepare& prepare, const std::vector<Fill>& fills,
                           const fs::path& dir, const std::string& corpus) {
  std::map<std::string, std::string> digests;
  const auto native = fill_all(kNative, prepare, fills, 2, dir / "native-2", &digests);
  check_recorded(corpus, digests);
  const auto one = fill_all(kNative, prepare, fills, 1, dir / "native-1");
  for (const Fill& f : fills) CHECK_MESSAGE(one.at(f.method) == native.at(f.method), f.method << ": 1 thread and 2 threads differ");
  for (const Cpu& cpu : cpus) {
    const auto there = fill_all(cpu, prepare, fills, 2, dir / cpu.name);
    for (const Fill& f : fills) {
      const auto& a = native.at(f.method);
      const auto& b = there.at(f.method);
      std::size_t differ = a.size() == b.size() ? 0 : std::max(a.size(), b.size());
      for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) differ += a[i] != b[i];
      CHECK_MESSAGE(differ == 0, corpus << " " << f.method << ": " << differ << " of " << a.size() << " clips differ between native and "
                                        << cpu.name);
    }
  }
}

const std::vector<std::string> kMethods = {"core", "windowed", "generalized", "segmented"};

}  // namespace cross_cpu

using namespace cross_cpu;

TEST_CASE("determinism (procedural, CLI): synth, import and every method's fill give the same bytes on every CPU and the recorded digests") {
  test::TempDir tmp("cross-cpu-procedural");
  std::vector<Cpu> cpus = emulated_cpus(tmp.path);
  cpus.insert(cpus.begin(), kNoFma);
  const Prepare prepare = [](const Cpu& cpu, const fs::path& db, const fs::path& dir) {
    run_on(cpu, {"synth", (dir / "bvh").string()}, dir / "synth.log");
    run_on(cpu, test::synth_import_args(db, dir / "bvh"), dir / "import.log");
  };
  std::vector<Fill> fills;
  for (const std::string& m : kMethods) fills.push_back({m, {}});
  check_same_everywhere(cpus, prepare, fills, tmp.path, "procedural");
}

TEST_CASE("determinism (Bandai, CLI): import and every method's fill give the same bytes on every CPU and the recorded digests") {
  test::TempDir tmp("cross-cpu-bandai");
  const auto data = test::bandai_dir();
  if (!data) return;
  std::vector<Cpu> cpus = emulated_cpus(tmp.path);
  cpus.insert(cpus.begin(), kNoFma);
  const Prepare prepare = [&](const Cpu& cpu, const fs::path& db, const fs::path& dir) {
    run_on(cpu, {"import", db.string(), data->string(), "--name-template", "dataset-1_{action}_{style}_{take}.bvh", "--neutral", "normal"},
           dir / "import.log");
  };
  // core fills all 84 cells; the others, minutes each under emulation, the cells of
  // kick and respond (respond_normal_001's foot contacts once flipped between CPUs) in
  // two styles.
  const std::vector<std::string> some = {"--actions", "kick,respond", "--styles", "angry,old"};
  const std::vector<Fill> fills = {{"core", {}}, {"windowed", some}, {"generalized", some}, {"segmented", some}};
  check_same_everywhere(cpus, prepare, fills, tmp.path, "bandai");
}
