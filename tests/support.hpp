#pragma once
// Test helpers: where the real data lives, scratch folders, the CLI binary.
// Tests that need ../shared/data print "[skipped] ..." (ctest reports them as
// skipped) unless STYLEFILL_REQUIRE_DATA=1, which turns the skip into a failure.

#include <doctest/doctest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace stylefill::test {

namespace fs = std::filesystem;

inline fs::path data_root() {
  if (const char* env = std::getenv("STYLEFILL_DATA")) return env;
  return fs::path(STYLEFILL_SOURCE_DIR) / ".." / "shared" / "data";
}

inline bool require_data() {
  const char* env = std::getenv("STYLEFILL_REQUIRE_DATA");
  return env && std::string(env) == "1";
}

// The Bandai-Namco BVH folder, or nullopt after reporting a skip (or failing).
inline std::optional<fs::path> bandai_dir() {
  const fs::path dir = data_root() / "bandai-namco-1" / "bvh";
  if (fs::is_directory(dir)) return dir;
  if (require_data()) {
    FAIL("STYLEFILL_REQUIRE_DATA=1 but the Bandai-Namco data is missing at " << dir.string());
  }
  std::cout << "[skipped] Bandai-Namco data not found at " << dir.string()
            << " (set STYLEFILL_DATA to the folder holding bandai-namco-1/)\n";
  return std::nullopt;
}

inline std::vector<fs::path> bandai_files() {
  std::vector<fs::path> out;
  if (auto dir = bandai_dir())
    for (const auto& e : fs::directory_iterator(*dir))
      if (e.path().extension() == ".bvh") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Tolerances of numeric regression tests, from tests/data/tolerances.json.
inline const nlohmann::json& tolerances() {
  static const nlohmann::json j = [] {
    std::ifstream in(fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "data" / "tolerances.json");
    REQUIRE_MESSAGE(in.good(), "tests/data/tolerances.json is missing");
    return nlohmann::json::parse(in);
  }();
  return j;
}

inline fs::path fixture(const std::string& name) { return fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "fixtures" / name; }

// A whole file's bytes ("" when it cannot be read).
inline std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A fresh empty folder under the build's temp area, removed when the object dies.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("stylefill-test-" + tag + "-" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

}  // namespace stylefill::test
