#pragma once
// Test helpers of the export suites: a line-level check of exported BVH text that is
// independent of our reader, an export's labels for re-importing it, and three.js's
// BVHLoader as a client of an export (tests/clients/three_check.mjs) compared with our FK.

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/motion/fk.hpp"
#include "support.hpp"

namespace stylefill::test {

// Which joint names hygiene_problem allows: any name import stores (printable ASCII,
// no whitespace or '{'), or only those readers bind by name (no ': . / [ ] \').
enum class NameRule { stored, bindable };

// A line-level check of a BVH file, independent of our reader, of what strict readers
// need: braces, OFFSET and CHANNELS on lines of their own; joint names of one token,
// unique and within `names`; whitespace after "Frames:" and "Frame Time:"; one frame
// per line with exactly the declared number of C-locale, finite numbers; LF only.
// Returns "" or the first problem, with its line number.
inline std::string hygiene_problem(const std::string& text, NameRule rule = NameRule::bindable) {
  std::istringstream in(text);
  std::string line;
  int n = 0, channels = 0, frames = -1, frame_lines = 0;
  bool motion = false, frame_time = false;
  std::set<std::string> names;
  const std::regex name_line(R"(^(ROOT|JOINT) ([!-z|}~]+)$)"), offset(R"(^OFFSET( \S+){3}$)"),
      chans(R"(^CHANNELS (\d)((?: [XYZ](?:position|rotation))*)$)"), frames_re(R"(^Frames:[ \t]+(\d+)$)"),
      time_re(R"(^Frame Time:[ \t]+(\S+)$)");
  auto number_ok = [](const std::string& tok) {
    if (tok.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;  // no nan, inf, ','
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    return *end == '\0' && std::isfinite(v);
  };
  auto numbers = [&](const std::string& s, int skip) {
    std::istringstream ss(s);
    std::string tok;
    int count = 0;
    for (int i = 0; ss >> tok; ++i)
      if (i >= skip) {
        if (!number_ok(tok)) return -1;
        ++count;
      }
    return count;
  };
  while (std::getline(in, line)) {
    ++n;
    const std::string where = "line " + std::to_string(n) + ": ";
    if (line.find('\r') != std::string::npos) return where + "CR";
    const std::size_t b = line.find_first_not_of(" \t");
    const std::string t = b == std::string::npos ? "" : line.substr(b);
    std::smatch m;
    if (!motion) {
      if (t == "MOTION") {
        motion = true;
      } else if (std::regex_match(t, m, name_line)) {
        if (rule == NameRule::bindable && m[2].str().find_first_of(":./[]\\") != std::string::npos)
          return where + "joint name " + m[2].str() + " holds property-path syntax";
        if (!names.insert(m[2]).second) return where + "duplicate joint name " + m[2].str();
      } else if (t.find('{') != std::string::npos || t.find('}') != std::string::npos) {
        if (t != "{" && t != "}") return where + "a brace shares its line";
      } else if (t.rfind("OFFSET", 0) == 0) {
        if (!std::regex_match(t, offset) || numbers(t, 1) != 3) return where + "bad OFFSET";
      } else if (std::regex_match(t, m, chans)) {
        const int k = std::stoi(m[1]);
        if (numbers(m[2], 0) != -1 && k != 0) return where + "bad CHANNELS";  // names, not numbers
        std::istringstream ss(m[2]);
        std::string c;
        int listed = 0;
        while (ss >> c) ++listed;
        if (listed != k) return where + "CHANNELS count differs from the list";
        channels += k;
      } else if (t != "HIERARCHY" && t != "End Site") {
        return where + "unexpected '" + t + "'";
      }
    } else if (frames < 0) {
      if (!std::regex_match(t, m, frames_re)) return where + "expected 'Frames: N'";
      frames = std::stoi(m[1]);
    } else if (!frame_time) {
      if (!std::regex_match(t, m, time_re) || !number_ok(m[1])) return where + "expected 'Frame Time: T'";
      frame_time = true;
    } else {
      if (numbers(t, 0) != channels) return where + "frame without exactly " + std::to_string(channels) + " numbers";
      ++frame_lines;
    }
  }
  if (frame_lines != frames || frames < 1) return "frame lines " + std::to_string(frame_lines) + " for Frames: " + std::to_string(frames);
  return "";
}

// EXPORTED/labels.csv: the export manifest's labels as a --labels CSV (paths relative
// to the CSV's folder), so that importing EXPORTED gives every clip its labels back.
inline fs::path manifest_labels_csv(const fs::path& exported) {
  const nlohmann::json manifest = nlohmann::json::parse(slurp(exported / "manifest.json"));
  std::string csv = "path,action,style,take\n";
  for (const auto& e : manifest["clips"])
    csv += e["path"].get<std::string>() + "," + e["action"].get<std::string>() + "," + e["style"].get<std::string>() +
           "," + e["take"].get<std::string>() + "\n";
  write_text(exported / "labels.csv", csv);
  return exported / "labels.csv";
}

// Node and three from tests/clients (scripts/install-deps.sh); false after a skip
// message, or a failure when STYLEFILL_REQUIRE_CLIENTS=1 (set by .ci/run).
inline bool three_available() {
  const fs::path three = fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "clients" / "node_modules" / "three" / "package.json";
  const bool node = std::system("command -v node > /dev/null 2>&1") == 0;
  if (node && fs::exists(three)) return true;
  const std::string why = !node ? "node is not installed" : "three is not installed in tests/clients";
  const char* req = std::getenv("STYLEFILL_REQUIRE_CLIENTS");
  if (req && std::string_view(req) == "1") FAIL("STYLEFILL_REQUIRE_CLIENTS=1 but " << why << " (scripts/install-deps.sh)");
  MESSAGE("skipping the three.js client test: " << why << " (run scripts/install-deps.sh)");
  return false;
}

struct ThreeResult {
  int code = -1;
  nlohmann::json summary;
};

// Writes what our FK says for every clip of the export at its first, middle and last
// frame (from the stored clip in the corpus, not the exported file), each joint under
// the name the file gives it (a portable export's joint_renames of the clip), and
// has three.js play the exported files.
inline ThreeResult three_check(const fs::path& db, const fs::path& exported, const fs::path& work) {
  auto corpus = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(corpus.ok());
  const nlohmann::json manifest = nlohmann::json::parse(slurp(exported / "manifest.json"));
  nlohmann::json expected = {{"tolerance_rel", tolerances()["three_js_world_position_rel"]},
                             {"clips", nlohmann::json::array()}};
  for (const auto& e : manifest["clips"]) {
    const motion::Animation a = corpus->load_animation(e["id"].get<std::int64_t>()).value();
    const nlohmann::json renamed = e.value("joint_renames", nlohmann::json::object());
    const auto world = motion::world_positions(a);
    const int J = a.skeleton->joint_count(), n = a.frame_count;
    const std::vector<int> frames = {0, n / 2, n - 1};
    nlohmann::json positions = nlohmann::json::object();
    for (int j = 0; j < J; ++j) {
      nlohmann::json per = nlohmann::json::array();
      for (int f : frames) {
        const Eigen::Vector3d& p = world[static_cast<std::size_t>(f) * J + j];
        per.push_back({p.x(), p.y(), p.z()});
      }
      const std::string& name = a.skeleton->joint(j).name;
      positions[renamed.value(name, name)] = per;
    }
    expected["clips"].push_back({{"file", (exported / e["path"].get<std::string>()).string()},
                                 {"height", motion::skeleton_height(a)},
                                 {"frame_time", a.frame_time},
                                 {"frames", frames},
                                 {"positions", positions}});
  }
  const fs::path in = work / "expected.json";
  write_text(in, expected.dump());
  const std::string script = (fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "clients" / "three_check.mjs").string();
  const std::string cmd = "node " + shell_quote(script) + " " + shell_quote(in.string()) + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string text;
  char buf[4096];
  while (std::size_t got = std::fread(buf, 1, sizeof buf, p)) text.append(buf, got);
  const int status = ::pclose(p);
  ThreeResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.summary = nlohmann::json::parse(text, nullptr, false);
  REQUIRE_MESSAGE(!r.summary.is_discarded(), "three_check.mjs printed: " << text);
  r.summary.erase("mismatches");  // shown by count
  MESSAGE("three.js r" << r.summary["three"].get<std::string>() << " on " << exported.filename().string() << ": "
                       << r.summary.dump());
  return r;
}

}  // namespace stylefill::test
