// The HTML report: the position encoding round-trips, the page is self-contained and
// its data cannot break out of the script element, the model's grid statuses,
// comparisons, contacts and provenance on the procedural and the Bandai corpus.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/procedural.hpp"
#include "stylefill/report/eval_section.hpp"
#include "stylefill/report/html.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/report/model.hpp"
#include "stylefill/report/positions.hpp"
#include "stylefill/transfer/foot_plants.hpp"

using namespace stylefill;
using stylefill::test::CliRun;
namespace fs = std::filesystem;

namespace {

double max_error(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).cwiseAbs().maxCoeff());
  return worst;
}

// The JSON between <script id="report-data" ...> and its </script>.
nlohmann::json page_data(const std::string& page) {
  const std::string tag = "<script id=\"report-data\" type=\"application/json\">";
  const auto a = page.find(tag);
  REQUIRE(a != std::string::npos);
  const auto b = page.find("</script>", a);
  REQUIRE(b != std::string::npos);
  auto j = nlohmann::json::parse(page.substr(a + tag.size(), b - a - tag.size()), nullptr, false);
  REQUIRE_FALSE(j.is_discarded());
  return j;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

report::EncodedPositions encoded_of(const nlohmann::json& p) {
  report::EncodedPositions e;
  e.frames = p["frames"];
  e.joints = p["joints"];
  for (int a = 0; a < 3; ++a) e.origin[a] = p["origin"][a];
  e.step = p["step"];
  e.data = p["data"];
  return e;
}

// The procedural demo corpus (synth + import, see cli_support.hpp) without the
// `drop` files, optionally enhanced.
fs::path demo_corpus(const test::TempDir& dir, const std::vector<std::string>& drop, bool enhance) {
  const CliRun synth = test::run_cli({"synth", (dir.path / "bvh").string()}, dir.path / "synth");
  REQUIRE_MESSAGE(synth.code == 0, synth.err);
  for (const auto& f : drop) REQUIRE(fs::remove(dir.path / "bvh" / f));
  const fs::path db = dir.path / "corpus.db";
  CliRun r = test::run_cli(test::synth_import_args(db, dir.path / "bvh"), dir.path / "import");
  REQUIRE_MESSAGE(r.code == 0, r.err);
  if (enhance) {
    r = test::run_cli({"enhance", db.string(), "--quiet"}, dir.path / "enhance");
    REQUIRE_MESSAGE(r.code == 0, r.err);
  }
  return db;
}

corpus::Corpus open_ro(const fs::path& db) {
  auto c = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE_MESSAGE(c.ok(), c.error().to_string());
  return std::move(c).value();
}

}  // namespace

TEST_CASE("report positions: the encoding round-trips within half a grid step and refuses bad input") {
  const auto anim = motion::procedural_action("walk", 2.0, 30, 1);
  REQUIRE(anim.ok());
  const auto pos = motion::world_positions(*anim);
  const int J = anim->skeleton->joint_count();
  const double height = motion::skeleton_height(*anim);
  auto enc = report::encode_positions(pos, anim->frame_count, J, height);
  REQUIRE_MESSAGE(enc.ok(), enc.error().to_string());
  CHECK(enc->step == doctest::Approx(height / report::kStepsPerHeight));
  auto dec = report::decode_positions(*enc);
  REQUIRE(dec.ok());
  CHECK(max_error(pos, *dec) <= 0.5 * enc->step * (1 + 1e-9));
  CHECK(max_error(pos, *dec) > 0);  // it is quantized, not a copy
  // Compressed: far fewer bytes than the 6 per value of the raw grid levels.
  CHECK(enc->data.size() < pos.size() * 6 / 2);

  SUBCASE("a path longer than the grid spans widens the step instead of clipping") {
    std::vector<Eigen::Vector3d> far = pos;
    for (int f = 0; f < anim->frame_count; ++f)
      for (int j = 0; j < J; ++j) far[static_cast<std::size_t>(f) * J + j].x() += 2.0 * height * f;
    auto e = report::encode_positions(far, anim->frame_count, J, height);
    REQUIRE(e.ok());
    CHECK(e->step > height / report::kStepsPerHeight);
    auto d = report::decode_positions(*e);
    REQUIRE(d.ok());
    CHECK(max_error(far, *d) <= 0.5 * e->step * (1 + 1e-9));
  }
  SUBCASE("non-finite positions and heights are refused") {
    std::vector<Eigen::Vector3d> bad = pos;
    bad[5].y() = std::nan("");
    auto e = report::encode_positions(bad, anim->frame_count, J, height);
    REQUIRE_FALSE(e.ok());
    CHECK(e.error().message.find("not finite") != std::string::npos);
    CHECK_FALSE(report::encode_positions(pos, anim->frame_count, J, 0.0).ok());
    CHECK_FALSE(report::encode_positions(pos, anim->frame_count + 1, J, height).ok());
  }
  SUBCASE("damaged data does not decode") {
    report::EncodedPositions e = *enc;
    e.frames += 1;
    CHECK_FALSE(report::decode_positions(e).ok());
    e = *enc;
    e.data[e.data.size() / 2] = e.data[e.data.size() / 2] == 'A' ? 'B' : 'A';
    CHECK_FALSE(report::decode_positions(e).ok());
    e = *enc;
    e.data.pop_back();
    CHECK_FALSE(report::decode_positions(e).ok());
  }
}

TEST_CASE("report page: self-contained, and no string in the data can close its script element") {
  const nlohmann::json data = {{"format", "stylefill-report"},
                               {"name", "</script><script>window.pwned = 1</script>"},
                               {"other", "caf\xc3\xa9 <!-- x"},
                               {"nested", {{"list", {1, 2.5, "</SCRIPT >"}}}}};
  const std::string page = report::render_html(data);
  // The template has three script elements: the error catcher, the data, the viewer.
  CHECK(count(page, "</script>") == 3);
  CHECK(count(page, "</SCRIPT") == 0);
  CHECK(count(page, "<!--") == 0);
  CHECK(page_data(page) == data);
  for (const char* remote : {"src=\"http", "href=\"http", "src=\"//", "href=\"//", "@import", "url(http"})
    CHECK_MESSAGE(page.find(remote) == std::string::npos, remote);
  CHECK(page.find("/*@") == std::string::npos);  // every placeholder filled
}

TEST_CASE("provenance links: read strictly, each damage named by its JSON pointer") {
  const nlohmann::json good = nlohmann::json::parse(R"({
    "schema": "stylefill-provenance", "schema_version": 1,
    "wasDerivedFrom": {"id": 4, "name": "kick_neutral_001"},
    "used": [{"id": 7, "role": "source_style", "share": 0.25}, {"id": 3, "role": "reference_neutral", "share": 0.25},
             {"id": 9, "role": "source_style", "share": 0.75}, {"id": 2, "role": "reference_neutral", "share": 0.75}]})");
  auto links = enhance::read_provenance_links(good, "db: clip 12");
  REQUIRE_MESSAGE(links.ok(), links.error().to_string());
  CHECK(links->derived_from == 4);
  CHECK(links->used.size() == 4);
  CHECK(links->main_source() == 9);

  const std::vector<std::pair<std::string, std::string>> damage = {
      {"/schema", "not \"stylefill-provenance\""},
      {"/schema_version", "version 4 is not 1 to 3"},
      {"/wasDerivedFrom/id", "missing or not an integer"},
      {"/used", "missing or not an array"},
      {"/used/1/role", "missing or not a string"},
      {"/used/2/share", "not between 0 and 1"},
      {"/used/0/id", "not a clip id"}};
  for (const auto& entry : damage) {
    // Named copies, not a structured binding: clang 14 cannot capture those in the
    // lambdas doctest's macros make (make tsan builds the tests with clang).
    const std::string& pointer = entry.first;
    const std::string& reason = entry.second;
    nlohmann::json doc = good;
    if (pointer == "/schema") doc["schema"] = "other";
    if (pointer == "/schema_version") doc["schema_version"] = 4;
    if (pointer == "/wasDerivedFrom/id") doc["wasDerivedFrom"]["id"] = "4";
    if (pointer == "/used") doc["used"] = nlohmann::json::object();
    if (pointer == "/used/1/role") doc["used"][1].erase("role");
    if (pointer == "/used/2/share") doc["used"][2]["share"] = 1.5;
    if (pointer == "/used/0/id") doc["used"][0]["id"] = 0;
    auto r = enhance::read_provenance_links(doc, "db: clip 12");
    REQUIRE_MESSAGE(!r.ok(), pointer);
    CHECK(r.error().file == "db: clip 12");
    CHECK_MESSAGE(r.error().message.find(pointer + ": " + reason) != std::string::npos, r.error().message);
  }
}

TEST_CASE("cell lists (report --cells, eval --holdout): ACTION:STYLE items are labels, anything else is a usage error") {
  auto ok = parse_cell_list("Walk:angry,kick:old", "--cells");
  REQUIRE(ok.ok());
  REQUIRE(ok->size() == 2);
  CHECK((*ok)[0] == std::pair<std::string, std::string>{"walk", "angry"});
  for (const char* bad : {"", "walk", "walk:angry,", ":angry", "walk:", "walk:../x", "walk:a b"}) {
    auto r = parse_cell_list(bad, "--holdout");
    REQUIRE_MESSAGE(!r.ok(), bad);
    CHECK(r.error().code == ErrorCode::usage);
    CHECK(r.error().to_string().find("--holdout") != std::string::npos);
  }
}

TEST_CASE("report cli: joint names as import stores them (path syntax, markup) stay data, and namespaced feet get contacts") {
  const test::TempDir dir("report-names");
  const CliRun synth = test::run_cli({"synth", (dir.path / "bvh").string()}, dir.path / "synth");
  REQUIRE_MESSAGE(synth.code == 0, synth.err);
  const std::string root = "</script><img\"src=x>";
  for (const auto& e : fs::directory_iterator(dir.path / "bvh")) {
    std::string text = test::slurp(e.path());
    for (std::size_t at = 0; (at = text.find("JOINT ", at)) != std::string::npos; at += 6) text.insert(at + 6, "mixamorig:");
    test::write_text(dir.path / "in" / e.path().filename(), test::replace_once(text, "ROOT Hips", "ROOT " + root));
  }
  const fs::path db = dir.path / "c.db", page = dir.path / "r.html";
  for (const std::vector<std::string>& args : {test::synth_import_args(db, dir.path / "in"),
                                               {"enhance", db.string(), "--quiet"},
                                               {"report", db.string(), "-o", page.string()}}) {
    const CliRun r = test::run_cli(args, dir.path / "log");
    REQUIRE_MESSAGE(r.code == 0, args[0] << ": " << r.err);
  }
  const std::string html = test::slurp(page);
  CHECK(count(html, "</script>") == 3);
  const nlohmann::json d = page_data(html);
  REQUIRE(d["skeletons"].size() == 1);
  const nlohmann::json& names = d["skeletons"][0]["names"];
  CHECK(names[0] == root);
  CHECK(names[15] == "mixamorig:LeftFoot");
  int contacts = 0;
  for (const auto& clip : d["clips"])
    for (const auto& c : clip["contacts"]) contacts += names[c["joint"].get<int>()] == "mixamorig:LeftFoot";
  CHECK(contacts == static_cast<int>(d["clips"].size()));
}

TEST_CASE("report (procedural): grid statuses, comparisons, provenance, contacts and positions from FK") {
  const test::TempDir dir("report-proc");
  // Without squat's neutral and angry clips, squat x angry cannot be filled and
  // squat x neutral is a neutral cell, never synthesized.
  const fs::path db = demo_corpus(dir, {"squat_neutral_001.bvh", "squat_angry_001.bvh"}, true);
  const corpus::Corpus c = open_ro(db);
  auto rep = report::build_report(c, {});
  REQUIRE_MESSAGE(rep.ok(), rep.error().to_string());
  const nlohmann::json& d = *rep;

  REQUIRE(d["actions"].size() == 4);
  REQUIRE(d["styles"].size() == 4);
  REQUIRE(d["cells"].size() == 16);
  std::map<std::string, std::string> status;
  for (const auto& cell : d["cells"]) {
    const std::string s = cell["status"];
    CHECK(std::find_if(std::begin(report::kCellStatuses), std::end(report::kCellStatuses),
                       [&](const char* k) { return s == k; }) != std::end(report::kCellStatuses));
    status[cell["action"].get<std::string>() + ":" + cell["style"].get<std::string>()] = s;
  }
  CHECK(status["kick:angry"] == "generated");
  CHECK(status["kick:neutral"] == "captured");
  CHECK(status["walk:proud"] == "captured");
  CHECK(status["squat:angry"] == "unfillable");
  CHECK(status["squat:neutral"] == "unfillable");
  for (const auto& cell : d["cells"])
    if (cell["action"] == "squat" && cell["style"] == "angry")
      CHECK(cell["reason"].get<std::string>().find("no 'neutral' clip") != std::string::npos);

  const auto records = c.list_clips();
  REQUIRE(records.ok());
  CHECK(d["clips"].size() == records->size());
  int generated = 0;
  for (const auto& r : *records) {
    const nlohmann::json& v = d["clips"][std::to_string(r.id)];
    CHECK(v["hash"] == r.hash);
    if (r.origin != corpus::Origin::generated) {
      CHECK(v["provenance"].is_null());
      continue;
    }
    ++generated;
    // The input is the same action's neutral take; the example is a real clip of the style.
    REQUIRE(v["input"].is_number_integer());
    REQUIRE(v["example"].is_number_integer());
    const auto input = c.clip(v["input"].get<std::int64_t>());
    const auto example = c.clip(v["example"].get<std::int64_t>());
    REQUIRE((input.ok() && example.ok()));
    CHECK(input->action == r.action);
    CHECK(input->style == "neutral");
    CHECK(example->style == r.style);
    CHECK(example->origin == corpus::Origin::captured);
    CHECK(v["provenance"]["entity"]["content_hash"] == r.hash);
    CHECK(v["frames"] == d["clips"][std::to_string(input->id)]["frames"]);
  }
  CHECK(generated == 3);  // kick x angry, proud, tired

  // One clip's positions and contacts against FK and contact detection.
  const corpus::ClipRecord& walk = *std::find_if(records->begin(), records->end(),
                                                 [](const auto& r) { return r.name == "walk_neutral_001"; });
  const nlohmann::json& v = d["clips"][std::to_string(walk.id)];
  const auto anim = c.load_animation(walk.id);
  REQUIRE(anim.ok());
  const auto fk = motion::world_positions(*anim);
  auto dec = report::decode_positions(encoded_of(v["positions"]));
  REQUIRE(dec.ok());
  CHECK(max_error(fk, *dec) <= 0.5 * v["positions"]["step"].get<double>() * (1 + 1e-9));
  const auto legs = transfer::find_legs(*anim->skeleton, {});
  REQUIRE(legs.ok());
  REQUIRE(legs->size() == 2);
  const auto contacts = transfer::detect_contacts(*anim, *legs, {});
  REQUIRE(v["contacts"].size() == 2);
  int planted = 0;
  for (std::size_t l = 0; l < 2; ++l) {
    CHECK(v["contacts"][l]["joint"] == (*legs)[l].foot);
    std::vector<char> shown(anim->frame_count, 0);
    for (const auto& range : v["contacts"][l]["ranges"])
      for (int f = range[0]; f <= range[1].get<int>(); ++f) shown[f] = 1;
    CHECK(shown == contacts.planted[l]);
    planted += static_cast<int>(std::count(shown.begin(), shown.end(), 1));
  }
  CHECK(planted > 0);  // a walk plants its feet
  // Bones: the root path (joint 0 and the moving root's ancestors) is not drawn.
  const auto& bones = d["skeletons"][v["skeleton"].get<int>()]["bone_parents"];
  CHECK(bones[0] == -1);
  CHECK(bones.size() == static_cast<std::size_t>(anim->skeleton->joint_count()));

  SUBCASE("--cells embeds the chosen cells with their inputs and examples only") {
    report::ReportOptions o;
    o.cells = {{"kick", "angry"}};
    auto only = report::build_report(c, o);
    REQUIRE(only.ok());
    CHECK((*only)["cells"].size() == 16);
    CHECK((*only)["clips"].size() == 3);  // generated, its input, its example
    o.cells = {{"kick", "sleepy"}};
    auto bad = report::build_report(c, o);
    REQUIRE_FALSE(bad.ok());
    CHECK(bad.error().code == ErrorCode::usage);
    CHECK(bad.error().message.find("unknown style 'sleepy'") != std::string::npos);
  }
  SUBCASE("a lower display rate keeps every k-th frame and maps contacts to it") {
    report::ReportOptions o;
    o.max_fps = 10;
    auto slow = report::build_report(c, o);
    REQUIRE(slow.ok());
    const nlohmann::json& s = (*slow)["clips"][std::to_string(walk.id)];
    CHECK(s["step_frames"] == 3);
    CHECK(s["frames"] == (anim->frame_count - 1) / 3 + 1);
    CHECK(s["fps"].get<double>() == doctest::Approx(10.0));
    auto sd = report::decode_positions(encoded_of(s["positions"]));
    REQUIRE(sd.ok());
    const int J = anim->skeleton->joint_count();
    for (int f = 0; f < s["frames"].get<int>(); ++f)
      for (int j = 0; j < J; ++j)
        CHECK(((*sd)[f * J + j] - fk[3 * f * J + j]).cwiseAbs().maxCoeff() <=
              0.5 * s["positions"]["step"].get<double>() * (1 + 1e-9));
  }
}

TEST_CASE("report cli: writes the page atomically, and bad options or eval folders are named") {
  const test::TempDir dir("report-cli");
  const fs::path db = demo_corpus(dir, {}, true);
  const fs::path out = dir.path / "r.html";
  const std::vector<std::string> report = {"report", db.string(), "-o", out.string()};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = report;
    args.insert(args.end(), extra.begin(), extra.end());
    return test::run_cli(args, dir.path / "report");
  };
  CliRun r = with({});
  REQUIRE_MESSAGE(r.code == 0, r.err);
  CHECK(r.out.find("16 cells, 16 clips embedded") != std::string::npos);
  const std::string page = test::slurp(out);
  CHECK(page_data(page)["format"] == "stylefill-report");

  r = with({"--cells", "walk:nope"});
  CHECK(r.code == 2);
  CHECK(r.err.find("unknown style 'nope'") != std::string::npos);
  CHECK(test::slurp(out) == page);  // a failed run leaves the old page

  // An eval folder: a broken eval.json is named; a good one is included.
  const fs::path ev = dir.path / "eval";
  fs::create_directories(ev);
  test::write_text(ev / "eval.json", "{\"summary\": [{\"method\": \"core\"}], ");
  r = with({"--eval", ev.string()});
  CHECK(r.code == 1);
  CHECK(r.err.find((ev / "eval.json").string() + ": not valid JSON") != std::string::npos);
  test::write_text(ev / "eval.json", "{\"rows\": []}");
  auto no_summary = report::eval_section(ev.string());
  REQUIRE_FALSE(no_summary.ok());
  CHECK(no_summary.error().message.find("no \"summary\" array") != std::string::npos);
  test::write_text(ev / "eval.json",
                   "{\"summary\": [{\"method\": \"core\", \"recognition\": 0.25}], \"table1\": {}, \"seconds\": 2}");
  test::write_text(ev / "recognition.svg", "<svg xmlns=\"http://www.w3.org/2000/svg\"><script>alert(1)</script></svg>");
  r = with({"--eval", ev.string()});
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const nlohmann::json with_eval = page_data(test::slurp(out));
  CHECK(with_eval["eval"]["summary"][0]["recognition"] == 0.25);
  // The SVG is an image (data URL), so its script cannot run in the page.
  CHECK(with_eval["eval"]["recognition_svg"].get<std::string>().rfind("data:image/svg+xml;base64,", 0) == 0);
  CHECK(test::slurp(out).find("alert(1)") == std::string::npos);
  // Per-cell verdicts go to the grid: the default method's rows of the whole corpus only.
  test::write_text(ev / "eval.json", R"({"summary": [{"method": "core"}], "rows": [
      {"protocol": "family", "split": "test", "action": "walk", "style": "old", "method": "identity", "restricted_k": 0, "synth": 1, "synth_hit": 0},
      {"protocol": "family", "split": "test", "action": "walk", "style": "old", "method": "core", "restricted_k": 0, "synth": 2, "synth_hit": 1, "predicted": ["old", "sad"]},
      {"protocol": "family", "split": "test", "action": "walk", "style": "old", "method": "core", "restricted_k": 1, "synth": 2, "synth_hit": 0}]})");
  auto cells = report::eval_section(ev.string());
  REQUIRE_MESSAGE(cells.ok(), cells.error().to_string());
  CHECK((*cells)["method"] == "core");
  REQUIRE((*cells)["cells"].size() == 1);
  CHECK((*cells)["cells"][0]["synth_hit"] == 1);
  CHECK((*cells)["cells"][0]["predicted"][1] == "sad");
  test::write_text(ev / "eval.json", R"({"summary": [], "rows": [{"protocol": "family", "split": "test", "action": "walk", "style": 3, "method": "core"}]})");
  auto bad_row = report::eval_section(ev.string());
  REQUIRE_FALSE(bad_row.ok());
  CHECK(bad_row.error().message.find("no \"style\" string") != std::string::npos);

  // A generated clip whose provenance lost its link: the report names the clip and the key.
  const std::string before = test::slurp(out);
  const std::string sql = "UPDATE provenance SET document = json_remove(document, '$.wasDerivedFrom.id') "
                          "WHERE clip_id = (SELECT max(clip_id) FROM provenance)";
  REQUIRE(std::system(("sqlite3 " + test::shell_quote(db.string()) + " " + test::shell_quote(sql)).c_str()) == 0);
  r = with({});
  CHECK(r.code == 1);
  CHECK_MESSAGE(r.err.find(": clip ") != std::string::npos, r.err);
  CHECK_MESSAGE(r.err.find("provenance /wasDerivedFrom/id: missing or not an integer") != std::string::npos, r.err);
  CHECK(test::slurp(out) == before);

  r = test::run_cli({"report", (dir.path / "none.db").string(), "-o", (dir.path / "x.html").string()}, dir.path / "none");
  CHECK(r.code == 1);
  CHECK_FALSE(fs::exists(dir.path / "x.html"));
}

TEST_CASE("report (Bandai): the filled corpus's page embeds every clip and stays small") {
  const test::TempDir tmp("report-bandai");
  const auto db = test::filled_bandai_corpus(tmp.path);
  if (!db) return;
  const fs::path out = tmp.path / "report.html";
  const CliRun r = test::run_cli({"report", db->string(), "-o", out.string()}, tmp.path / "log");
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const std::string page = test::slurp(out);
  const nlohmann::json d = page_data(page);
  MESSAGE("Bandai report: " << page.size() << " bytes, " << d["clips"].size() << " clips");
  CHECK(page.size() < 30u * 1000 * 1000);
  CHECK(d["cells"].size() == 16 * 15);
  CHECK(d["clips"].size() == 174 + 126);
  std::map<std::string, int> n;
  for (const auto& c : d["cells"]) ++n[c["status"]];
  CHECK(n["generated"] == 84);
  CHECK(n["captured"] == 156);
  for (const auto& [id, v] : d["clips"].items()) {
    CHECK(v["step_frames"] == 1);  // 30 fps: nothing dropped
    if (v["origin"] == "generated") CHECK((v["input"].is_number() && v["example"].is_number()));
  }
}
