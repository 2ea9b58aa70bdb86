// The Python module (`import stylefill`, lib/python/module.cpp): opens a corpus
// read-only and returns each clip's arrays exactly as the npz export writes them.
// Skips when the build has no module (pybind11-dev missing) or no python3 imports
// numpy, unless STYLEFILL_REQUIRE_NUMPY=1 (set by .ci/run), which makes either a failure.
#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace python_module_test {

namespace fs = std::filesystem;

// The folder holding the built module (build/python/stylefill*.so), or nullopt after a skip.
std::optional<fs::path> module_dir() {
  const fs::path dir = fs::path(STYLEFILL_BUILD_DIR) / "python";
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().rfind("stylefill.", 0) == 0 && e.path().extension() == ".so") return dir;
  const char* req = std::getenv("STYLEFILL_REQUIRE_NUMPY");
  if (req && std::string_view(req) == "1") FAIL("STYLEFILL_REQUIRE_NUMPY=1 but the build has no Python module (pybind11-dev)");
  std::cout << "[skipped] the build has no Python module (install pybind11-dev: scripts/install-deps.sh)\n";
  return std::nullopt;
}

// Debian's python3 (the module is built for it), when it imports numpy.
std::optional<std::string> python() {
  if (std::system("/usr/bin/python3 -c 'import numpy' > /dev/null 2>&1") == 0) return std::string("/usr/bin/python3");
  const char* req = std::getenv("STYLEFILL_REQUIRE_NUMPY");
  if (req && std::string_view(req) == "1") FAIL("STYLEFILL_REQUIRE_NUMPY=1 but /usr/bin/python3 cannot import numpy");
  std::cout << "[skipped] /usr/bin/python3 cannot import numpy (install python3-numpy)\n";
  return std::nullopt;
}

const char* kCheck = R"(
import sys, json, numpy as np
import stylefill
db, npz, missing = sys.argv[1:4]
c = stylefill.Corpus(db)
z = np.load(npz, allow_pickle=False)
clips = c.clips()
out = {"version": stylefill.__version__, "clips": len(clips), "neutral": c.neutral_style, "differ": [], "provenance": 0}
assert [k["id"] for k in clips] == list(z["clip_id"])
for i, k in enumerate(clips):
    a = c.clip(k["id"])
    s, n = z["clip_start"][i], z["clip_frames"][i]
    for key in ("rotations", "translations", "root_position", "contacts"):
        if a[key].dtype != z[key].dtype or not np.array_equal(a[key], z[key][s:s + n]):
            out["differ"].append([k["id"], key])
    if a["content_hash"] != z["clip_content_hash"][i] or a["channels"].shape[0] != n:
        out["differ"].append([k["id"], "labels"])
    p = c.provenance(k["id"])
    if k["origin"] == "generated":
        out["provenance"] += json.loads(p)["wasDerivedFrom"]["id"] > 0
    elif p is not None:
        out["differ"].append([k["id"], "provenance"])
sk = c.skeleton(clips[0]["id"])
out["skeleton"] = list(sk["names"]) == list(z["joint_names"]) and np.array_equal(sk["parents"], z["joint_parents"])
try:
    stylefill.Corpus(missing)
except stylefill.Error as e:
    out["error"] = str(e)
try:
    c.clip(10**9)
except stylefill.Error as e:
    out["unknown"] = str(e)
print(json.dumps(out))
)";

}  // namespace python_module_test

TEST_CASE("python module: import stylefill reads a filled corpus read-only, every clip's arrays equal the npz export's") {
  using namespace python_module_test;
  const auto dir = module_dir();
  if (!dir) return;
  const auto py = python();
  if (!py) return;
  const stylefill::test::TempDir tmp("pymodule");
  const fs::path db = stylefill::test::synth_corpus(tmp.path);
  REQUIRE(stylefill::test::run_cli({"enhance", db.string(), "--quiet"}, tmp.path / "enhance").code == 0);
  const fs::path npz = tmp.path / "c.npz";
  REQUIRE(stylefill::test::run_cli({"export", db.string(), npz.string(), "--format", "npz"}, tmp.path / "export").code == 0);
  const std::string before = stylefill::test::slurp(db);
  std::ofstream(tmp.path / "check.py") << kCheck;
  const fs::path out = tmp.path / "check.out";
  const std::string cmd = "PYTHONPATH=" + stylefill::test::shell_quote(dir->string()) + " " + *py + " " +
                          stylefill::test::shell_quote((tmp.path / "check.py").string()) + " " +
                          stylefill::test::shell_quote(db.string()) + " " + stylefill::test::shell_quote(npz.string()) + " " +
                          stylefill::test::shell_quote((tmp.path / "none.db").string()) + " > " +
                          stylefill::test::shell_quote(out.string()) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string text = stylefill::test::slurp(out);
  REQUIRE_MESSAGE(rc == 0, text);
  const nlohmann::json got = nlohmann::json::parse(text);
  CHECK(got["clips"] == 16);
  CHECK(got["differ"].empty());
  CHECK(got["provenance"] == 3);
  CHECK(got["skeleton"] == true);
  CHECK(got["neutral"] == "neutral");
  CHECK(got["error"].get<std::string>().find("none.db") != std::string::npos);
  CHECK(got["unknown"].get<std::string>().find("1000000000") != std::string::npos);
  CHECK(stylefill::test::slurp(db) == before);  // read-only: not a byte changed
}
