// `stylefill transfer` on the real Bandai-Namco data: kick stylized as angry from the
// corpus, explicit clips, and the output checked as a user would (reads back, same
// path, feet planted, imports).
#include <doctest/doctest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "stylefill/bvh/reader.hpp"
#include "stylefill/motion/builder.hpp"
#include "stylefill/motion/motion.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace {

int run_cli(const std::string& args, const fs::path& log) {
  const std::string cmd = test::shell_quote(STYLEFILL_BINARY) + " " + args + " >" + test::shell_quote(log.string() + ".out") +
                          " 2>" + test::shell_quote(log.string() + ".err") + " </dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

motion::Motion euler_motion(const fs::path& p) {
  auto doc = bvh::read_bvh_file(p.string());
  REQUIRE_MESSAGE(doc.ok(), doc.error().to_string());
  auto a = motion::build_animation(*doc);
  REQUIRE(a.ok());
  motion::MotionSettings ms;
  ms.rotations = motion::RotationDofs::euler;
  auto m = motion::decompose(*a, ms);
  REQUIRE(m.ok());
  return std::move(m).value();
}

void check_same_path(const motion::Motion& a, const motion::Motion& b) {
  REQUIRE(a.frame_count == b.frame_count);
  REQUIRE(a.path_a.size() == b.path_a.size());
  for (int f = 0; f < a.frame_count; ++f) {
    CHECK(std::abs(a.path_a[f] - b.path_a[f]) < 1e-9);
    CHECK(std::abs(a.path_b[f] - b.path_b[f]) < 1e-9);
    CHECK(std::abs(a.heading[f] - b.heading[f]) < 1e-7);
  }
}

}  // namespace

TEST_CASE("transfer (Bandai): kick as angry from the corpus reads back with the same path and planted feet") {
  const auto dir = test::bandai_dir();
  if (!dir) return;
  test::TempDir tmp("transfer-bandai");
  const fs::path db = tmp.path / "c.db";
  REQUIRE(run_cli("import " + test::shell_quote(db.string()) + " " + test::shell_quote(dir->string()) +
                      " --name-template 'dataset-1_{action}_{style}_{take}.bvh' --neutral normal",
                  tmp.path / "import") == 0);
  const fs::path target = *dir / "dataset-1_kick_normal_001.bvh";
  for (std::string method : {"core", "windowed", "generalized", "segmented"}) {
    CAPTURE(method);
    const fs::path out = tmp.path / ("kick_angry_" + method + ".bvh");
    const fs::path log = tmp.path / ("t_" + method);
    REQUIRE(run_cli("transfer --corpus " + test::shell_quote(db.string()) + " --style angry --target " +
                        test::shell_quote(target.string()) + " -o " + test::shell_quote(out.string()) + " --json --method " +
                        method,
                    log) == 0);
    const auto j = nlohmann::json::parse(test::slurp(log.string() + ".out"));
    REQUIRE(!j["used"].empty());
    // Where segmented cut the clip, and only for segmented.
    CHECK(j.contains("segment_starts") == (method == "segmented"));
    if (method == "segmented") {
      const auto starts = j["segment_starts"].get<std::vector<int>>();
      MESSAGE("segmented: " << starts.size() << " segments");
      REQUIRE(!starts.empty());
      CHECK(starts.front() == 0);
      CHECK(std::is_sorted(starts.begin(), starts.end()));
    }
    // The clips used, each once with its role (a pair's share counts for both its clips):
    // each role's shares sum to 1.
    double styled = 0, neutral = 0;
    for (const auto& u : j["used"]) {
      CHECK(u["action"].get<std::string>() != "kick");
      CHECK(!u["name"].get<std::string>().empty());
      const std::string role = u["role"].get<std::string>();
      CHECK((role == "source_style" || role == "reference_neutral"));
      (role == "source_style" ? styled : neutral) += u["share"].get<double>();
    }
    CHECK(styled == doctest::Approx(1.0).epsilon(1e-9));
    CHECK(neutral == doctest::Approx(1.0).epsilon(1e-9));
    // The same object, key for key, as a generated clip's provenance `quality`.
    const auto provenance_schema =
        nlohmann::json::parse(test::slurp(fs::path(STYLEFILL_SOURCE_DIR) / "schemas" / "provenance.schema.json"));
    const auto& m = j["quality"];
    std::vector<std::string> keys;
    for (const auto& [k, v] : m.items()) keys.push_back(k);
    std::vector<std::string> schema_keys;
    for (const auto& [k, v] : provenance_schema["properties"]["quality"]["properties"].items()) schema_keys.push_back(k);
    CHECK(keys == schema_keys);
    MESSAGE(method << ": skate input " << m["foot_skate_input"] << " raw " << m["foot_skate_raw"] << " cleaned "
                   << m["foot_skate_cleaned"] << ", mean |dof change| " << m["mean_abs_dof_change"]);
    CHECK(m["contact_frames"].get<int>() > 20);
    CHECK(m["foot_skate_cleaned"].get<double>() <= m["foot_skate_input"].get<double>() + 0.01);
    CHECK(m["max_root_path_deviation"].get<double>() == 0.0);
    CHECK(m["mean_abs_dof_change"].get<double>() > 0.5);
    check_same_path(euler_motion(target), euler_motion(out));
  }
  // The output imports back into a corpus.
  const fs::path back = tmp.path / "back";
  fs::create_directories(back);
  fs::copy_file(tmp.path / "kick_angry_windowed.bvh", back / "kick_angry_001.bvh");
  CHECK(run_cli("import " + test::shell_quote((tmp.path / "back.db").string()) + " " + test::shell_quote(back.string()) +
                    " --name-template '{action}_{style}_{take}.bvh'",
                tmp.path / "reimport") == 0);
}

TEST_CASE("transfer (Bandai): explicit --source/--reference, and usage errors exit 2") {
  const auto dir = test::bandai_dir();
  if (!dir) return;
  test::TempDir tmp("transfer-explicit");
  const auto f = [&](const char* n) { return test::shell_quote((*dir / n).string()); };
  const fs::path out = tmp.path / "o.bvh";
  CHECK(run_cli("transfer --target " + f("dataset-1_punch_normal_001.bvh") + " --source " +
                    f("dataset-1_walk_old_001.bvh") + " --reference " + f("dataset-1_walk_normal_001.bvh") + " -o " +
                    test::shell_quote(out.string()),
                tmp.path / "ok") == 0);
  check_same_path(euler_motion(*dir / "dataset-1_punch_normal_001.bvh"), euler_motion(out));
  CHECK(run_cli("transfer --target " + f("dataset-1_punch_normal_001.bvh") + " --source " +
                    f("dataset-1_walk_old_001.bvh") + " -o x.bvh",
                tmp.path / "usage") == 2);
  CHECK(run_cli("transfer --target " + f("dataset-1_punch_normal_001.bvh") + " --source " +
                    f("dataset-1_walk_old_001.bvh") + " --reference " + f("dataset-1_walk_normal_001.bvh") +
                    " --method fancy -o x.bvh",
                tmp.path / "method") == 2);
  CHECK(test::slurp(tmp.path / "method.err").find("unknown method 'fancy'") != std::string::npos);
}
