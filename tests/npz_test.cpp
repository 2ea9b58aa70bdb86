// The npz export (`export --format npz`), read by NumPy as learning code reads it:
// the archive writer's bytes, ZIP64, atomic replacement, and on the filled Bandai corpus
// FK, contacts, captured-only statistics and eval's family split against stylefill's own.
// Needs a python3 with numpy (Debian's python3-numpy, scripts/install-deps.sh); without
// one the tests skip, unless STYLEFILL_REQUIRE_NUMPY=1, which makes that a failure.
#include <doctest/doctest.h>
#include <signal.h>

#include <cstdlib>
#include <limits>
#include <tuple>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "db_support.hpp"
#include "stylefill/corpus/encoding.hpp"
#include "stylefill/base/npz.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/eval/protocol.hpp"
#include "stylefill/eval/setup.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/transfer/settings.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

namespace npz_test {

// A python3 that imports numpy: $PATH's, then Debian's (/usr/bin/python3).
std::optional<std::string> numpy_python() {
  for (const std::string py : {"python3", "/usr/bin/python3"})
    if (std::system(("command -v " + py + " > /dev/null 2>&1 && " + py + " -c 'import numpy' > /dev/null 2>&1").c_str()) == 0)
      return py;
  const char* req = std::getenv("STYLEFILL_REQUIRE_NUMPY");
  if (req && std::string_view(req) == "1") FAIL("STYLEFILL_REQUIRE_NUMPY=1 but no python3 imports numpy (scripts/install-deps.sh)");
  std::cout << "[skipped] no python3 imports numpy (install python3-numpy: scripts/install-deps.sh)\n";
  return std::nullopt;
}

// Runs `python -c SCRIPT ARGS...`; returns its exit code and standard output.
std::pair<int, std::string> python(const std::string& py, const std::string& script, const std::vector<std::string>& args,
                                   const fs::path& work) {
  const fs::path file = work / "script.py", out = work / "python.out";
  std::ofstream(file) << script;
  std::string cmd = py + " " + test::shell_quote(file.string());
  for (const std::string& a : args) cmd += " " + test::shell_quote(a);
  const int rc = std::system((cmd + " > " + test::shell_quote(out.string()) + " 2>&1").c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, test::slurp(out)};
}

std::string raw(const std::vector<double>& v) { return std::string(reinterpret_cast<const char*>(v.data()), v.size() * 8); }

// Writes an archive of every dtype the export uses; `limit` is NpzWriter's zip64_limit.
void write_sample(const fs::path& path, std::uint64_t limit) {
  auto w = NpzWriter::create(path.string(), NpzWriter::Options{limit, /*replace=*/true});
  REQUIRE(w.ok());
  REQUIRE(w->declare("scalar", npy_i8(), {}, std::string("\x2a\0\0\0\0\0\0\0", 8)).ok());
  auto text = npy_text_array(std::vector<std::string>{"walk", "mixamorig:Hips", "", "caf\xc3\xa9"}, "labels");
  REQUIRE(text.ok());
  REQUIRE(w->declare("nested/text", text->first, {4}, text->second).ok());
  REQUIRE(w->declare("json", npy_bytes(9), {}, "{\"a\": 1}\n").ok());
  REQUIRE(w->declare("flags", npy_bool(), {2, 3}, std::string("\1\0\1\0\0\1", 6)).ok());
  REQUIRE(w->declare("empty", npy_f8(), {2, 0}).ok());
  auto big = w->declare("streamed", npy_f8(), {4, 2, 3});
  REQUIRE(big.ok());
  REQUIRE_FALSE(w->declare("streamed", npy_f8(), {1}).ok());  // duplicate
  REQUIRE(w->lay_out().ok());
  std::vector<double> v(24);
  for (int i = 0; i < 24; ++i) v[i] = i * 0.5 - 3;
  // Written back to front, in two pieces, as the export writes clips into one array.
  REQUIRE(w->write(*big, 96, raw(std::vector<double>(v.begin() + 12, v.end()))).ok());
  REQUIRE(w->write(*big, 0, raw(std::vector<double>(v.begin(), v.begin() + 12))).ok());
  REQUIRE_FALSE(w->write(*big, 190, raw({1.0})).ok());  // past the end
  REQUIRE(w->commit().ok());
}

const char* kSampleCheck = R"(
import sys, json, zipfile, numpy as np
z = np.load(sys.argv[1], allow_pickle=False)
assert sorted(z.files) == sorted(["scalar", "nested/text", "json", "flags", "empty", "streamed"]), z.files
assert z["scalar"].shape == () and z["scalar"].dtype == np.int64 and int(z["scalar"]) == 42
assert list(z["nested/text"]) == ["walk", "mixamorig:Hips", "", "caf\u00e9"], z["nested/text"]
assert json.loads(z["json"].item()) == {"a": 1}
assert z["flags"].dtype == bool and z["flags"].tolist() == [[True, False, True], [False, False, True]]
assert z["empty"].shape == (2, 0)
assert np.array_equal(z["streamed"], (np.arange(24) * 0.5 - 3).reshape(4, 2, 3))
with zipfile.ZipFile(sys.argv[1]) as f:
    assert f.testzip() is None  # every CRC-32
    print("zip64" if any(i.file_size >= 0 and i.header_offset >= 0 and i.extra for i in f.infolist()) else "zip32")
)";

// stylefill's own figures for the stored clips of `db`, in export (id) order, for
// check_npz.py: FK positions and contacts (the foot cleanup's rule), heights, each
// clip's stored OFFSETs, and eval's family folds as eval's own setup makes them.
void write_reference(const fs::path& db, const fs::path& dir) {
  auto corpus = corpus::Corpus::open(db.string(), corpus::OpenMode::read_only);
  REQUIRE(corpus.ok());
  auto clips = corpus->list_clips();
  REQUIRE(clips.ok());
  const transfer::FootSettings feet = transfer::TransferSettings{}.feet;
  nlohmann::json ref;
  std::ofstream positions(dir / "positions.f64", std::ios::binary), contacts(dir / "contacts.u8", std::ios::binary);
  for (const corpus::ClipRecord& r : *clips) {
    auto anim = corpus->load_animation(r.id);
    REQUIRE(anim.ok());
    const auto world = motion::world_positions(*anim);
    positions.write(reinterpret_cast<const char*>(world.data()), static_cast<std::streamsize>(world.size() * 24));
    auto legs = transfer::find_legs(*anim->skeleton, feet);
    REQUIRE(legs.ok());
    REQUIRE(legs->size() == 2);
    const transfer::Contacts c = transfer::detect_contacts(*anim, *legs, feet);
    for (int f = 0; f < anim->frame_count; ++f)
      for (std::size_t l = 0; l < legs->size(); ++l) contacts.put(c.planted[l][f] ? 1 : 0);
    ref["clip_ids"].push_back(r.id);
    ref["heights"].push_back(motion::skeleton_height(*anim));
    nlohmann::json offsets = nlohmann::json::array();
    for (int j = 0; j < anim->skeleton->joint_count(); ++j) {
      const Eigen::Vector3d& o = anim->skeleton->joint(j).offset;
      offsets.push_back({o.x(), o.y(), o.z()});
    }
    ref["offsets"].push_back(offsets);
  }
  auto ec = eval::load_eval_corpus(*corpus, "", 1);
  REQUIRE(ec.ok());
  for (const eval::Fold& f : eval::make_folds(eval::Protocol::family, ec->evaluable, ec->families)) {
    nlohmann::json fold = {{"partition", eval::to_string(ec->split.at(f.name))}, {"test", nlohmann::json::array()}};
    for (std::size_t i = 0; i < clips->size(); ++i) {
      const corpus::ClipRecord& r = (*clips)[i];
      if (r.origin == corpus::Origin::captured && f.hides(r.action, r.style, ec->neutral)) fold["test"].push_back(i);
    }
    ref["split"][f.name] = fold;
  }
  std::ofstream(dir / "ref.json") << ref.dump();
}

// Runs tests/python/check_npz.py on `npz` against write_reference(db, dir); its summary.
nlohmann::json check_npz(const std::string& py, const fs::path& db, const fs::path& npz, const fs::path& dir) {
  write_reference(db, dir);
  const fs::path script = fs::path(STYLEFILL_SOURCE_DIR) / "tests" / "python" / "check_npz.py";
  const std::string cmd = py + " " + test::shell_quote(script.string()) + " " + test::shell_quote(npz.string()) + " " +
                          test::shell_quote(dir.string()) + " > " + test::shell_quote((dir / "check.json").string());
  const int rc = std::system(cmd.c_str());
  const std::string text = test::slurp(dir / "check.json");
  MESSAGE(text);
  REQUIRE(WIFEXITED(rc));
  nlohmann::json got = nlohmann::json::parse(text);
  CHECK(got["failures"].empty());
  CHECK(WEXITSTATUS(rc) == 0);
  CHECK(got["format"] == "stylefill-npz");
  CHECK(got["worst_position_error_heights"].get<double>() < 1e-9);
  CHECK(got["unit_quaternions"].get<double>() < 1e-14);
  CHECK(got["contact_mismatches"] == 0);
  CHECK(got["generated_shift"].get<double>() > 1e-6);
  return got;
}

}  // namespace npz_test

TEST_CASE("npz writer: NumPy reads every dtype, a streamed array, nested keys and ZIP64, the bytes repeat, nothing is left behind") {
  const test::TempDir tmp("npz-writer");
  const auto py = npz_test::numpy_python();
  if (!py) return;
  const fs::path a = tmp.path / "a.npz", b = tmp.path / "b.npz", big = tmp.path / "zip64.npz";
  npz_test::write_sample(a, 0xFFFFFFFFull);
  npz_test::write_sample(b, 0xFFFFFFFFull);
  npz_test::write_sample(big, 64);  // every entry past 64 bytes, and the directory, in ZIP64 form
  CHECK(test::slurp(a) == test::slurp(b));
  CHECK(test::slurp(a) != test::slurp(big));
  const auto [rc, out] = npz_test::python(*py, npz_test::kSampleCheck, {a.string()}, tmp.path);
  CHECK_MESSAGE(rc == 0, out);
  CHECK(out == "zip32\n");
  const auto [rc64, out64] = npz_test::python(*py, npz_test::kSampleCheck, {big.string()}, tmp.path);
  CHECK_MESSAGE(rc64 == 0, out64);
  CHECK(out64 == "zip64\n");

  // A writer that never commits leaves neither the file nor its temporary file; a stale
  // temporary file (a killed writer's, unlocked) is removed by the next writer.
  {
    auto w = NpzWriter::create((tmp.path / "never.npz").string());
    REQUIRE(w.ok());
    REQUIRE(w->declare("x", npy_f8(), {1}).ok());
    REQUIRE(w->lay_out().ok());
  }
  std::ofstream(tmp.path / ".a.npz.stylefill-npz-1-deadbeef") << "left by a killed writer";
  npz_test::write_sample(a, 0xFFFFFFFFull);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(tmp.path)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"a.npz", "b.npz", "python.out", "script.py", "zip64.npz"});
  for (const char* bad : {"\xff", "caf\xc3", "\xc0\xaf", "\xed\xa0\x80"})  // stray byte, cut, overlong, surrogate
    CHECK_FALSE(npy_text_array(std::vector<std::string>{bad}, "label").ok());

  // A live writer's temporary file (locked) survives another writer's sweep; that one
  // commits first, so the live one's final rename refuses to replace it.
  {
    auto live = NpzWriter::create((tmp.path / "race.npz").string());
    REQUIRE(live.ok());
    REQUIRE(live->declare("x", npy_f8(), {1}, npz_test::raw({1.0})).ok());
    REQUIRE(live->lay_out().ok());
    npz_test::write_sample(tmp.path / "race.npz", 0xFFFFFFFFull);
    int temporaries = 0;
    for (const auto& e : fs::directory_iterator(tmp.path))
      temporaries += e.path().filename().string().rfind(".race.npz.stylefill-npz-", 0) == 0;
    CHECK(temporaries == 1);
    const Status st = live->commit();
    REQUIRE_FALSE(st.ok());
    CHECK(st.error().code == ErrorCode::conflict);
  }
  const auto [rc_race, out_race] = npz_test::python(*py, npz_test::kSampleCheck, {(tmp.path / "race.npz").string()}, tmp.path);
  CHECK_MESSAGE(rc_race == 0, out_race);
}

TEST_CASE("export --format npz (procedural): usage errors, an existing file is kept without --force, a holdout fold, a killed export leaves the old file") {
  const test::TempDir tmp("npz-cli");
  const auto py = npz_test::numpy_python();
  if (!py) return;
  const fs::path db = test::synth_corpus(tmp.path);
  REQUIRE(test::run_cli({"enhance", db.string(), "--quiet"}, tmp.path / "enhance").code == 0);
  const fs::path out = tmp.path / "c.npz";
  const std::string o = out.string(), d = db.string();
  CHECK(test::run_cli({"export", d, o, "--format", "npz", "--portable"}, tmp.path / "log").code == 2);
  CHECK(test::run_cli({"export", d, (tmp.path / "bvh").string(), "--split", "family"}, tmp.path / "log").code == 2);
  CHECK(test::run_cli({"export", d, o, "--format", "npz", "--split", "holdout=walk"}, tmp.path / "log").code == 2);
  const test::CliRun unknown = test::run_cli({"export", d, o, "--format", "npz", "--split", "holdout=jump:proud"}, tmp.path / "log");
  CHECK(unknown.code == 2);
  CHECK(unknown.err.find("jump:proud cannot be held out") != std::string::npos);
  CHECK_FALSE(fs::exists(out));

  const test::CliRun first = test::run_cli({"export", d, o, "--format", "npz", "--split", "holdout=walk:proud,squat:tired"},
                                           tmp.path / "first");
  REQUIRE_MESSAGE(first.code == 0, first.err);
  CHECK(first.out.find("16 clips (13 captured, 3 generated") != std::string::npos);
  const std::string bytes = test::slurp(out);
  const test::CliRun again = test::run_cli({"export", d, o, "--format", "npz"}, tmp.path / "again");
  CHECK(again.code == 1);
  CHECK(again.err.find("file exists") != std::string::npos);
  CHECK(test::slurp(out) == bytes);
  for (const int n : {1, 16}) {
    CAPTURE(n);
    const test::CliRun killed = test::run_cli({"export", d, o, "--format", "npz", "--force"}, tmp.path / "killed",
                                              {test::test_hook_env("kill-after-file:" + std::to_string(n))});
    CHECK(killed.code == 128 + SIGKILL);
    CHECK(test::slurp(out) == bytes);
  }
  const test::CliRun forced = test::run_cli({"export", d, o, "--format", "npz", "--force", "--split",
                                             "holdout=walk:proud,squat:tired"}, tmp.path / "forced");
  REQUIRE_MESSAGE(forced.code == 0, forced.err);
  CHECK(test::slurp(out) == bytes);  // the same corpus and options: the same bytes
  int temporaries = 0;
  for (const auto& e : fs::directory_iterator(tmp.path))
    temporaries += e.path().filename().string().find(".stylefill-npz-") != std::string::npos;
  CHECK(temporaries == 0);  // the killed exports' temporary files went with the next export

  const char* check = R"(
import sys, json, numpy as np
z = np.load(sys.argv[1], allow_pickle=False)
def rows(key):
    return sorted(zip(map(str, z["clip_action"][z[key]]), map(str, z["clip_style"][z[key]]), map(str, z["clip_origin"][z[key]])))
print(json.dumps({"test": rows("split/holdout/test"), "train": rows("split/holdout/train")}))
)";
  const auto [rc, text] = npz_test::python(*py, check, {o}, tmp.path);
  REQUIRE_MESSAGE(rc == 0, text);
  const nlohmann::json got = nlohmann::json::parse(text);
  CHECK(got["test"] == nlohmann::json::parse(R"([["squat","tired","captured"],["walk","proud","captured"]])"));
  // Every other captured clip, and the one fill of a style no hidden clip has (angry).
  nlohmann::json train = nlohmann::json::array();
  for (const auto& [a, st, origin] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"kick", "angry", "generated"}, {"kick", "neutral", "captured"}, {"squat", "angry", "captured"},
           {"squat", "neutral", "captured"}, {"squat", "proud", "captured"}, {"walk", "angry", "captured"},
           {"walk", "neutral", "captured"}, {"walk", "tired", "captured"}, {"wave", "angry", "captured"},
           {"wave", "neutral", "captured"}, {"wave", "proud", "captured"}, {"wave", "tired", "captured"}})
    train.push_back({a, st, origin});
  CHECK(got["train"] == train);

  // --force replaces only an earlier stylefill npz: never the corpus, a link or another file.
  const std::string corpus_bytes = test::slurp(db);
  const test::CliRun over_db = test::run_cli({"export", d, d, "--format", "npz", "--force"}, tmp.path / "over-db");
  CHECK(over_db.code == 1);
  CHECK(over_db.err.find("not a stylefill npz") != std::string::npos);
  CHECK(test::slurp(db) == corpus_bytes);
  fs::create_symlink(out, tmp.path / "link.npz");
  const test::CliRun over_link = test::run_cli({"export", d, (tmp.path / "link.npz").string(), "--format", "npz", "--force"},
                                               tmp.path / "over-link");
  CHECK(over_link.code == 1);
  CHECK(over_link.err.find("symbolic link") != std::string::npos);
  CHECK(fs::is_symlink(tmp.path / "link.npz"));

  // The whole archive against stylefill's own figures, as on Bandai.
  const fs::path ref_dir = tmp.path / "ref";
  fs::create_directories(ref_dir);
  const fs::path family = tmp.path / "family.npz";
  REQUIRE(test::run_cli({"export", d, family.string(), "--format", "npz", "--split", "family"}, tmp.path / "family").code == 0);
  const nlohmann::json full = npz_test::check_npz(*py, db, family, ref_dir);
  CHECK(full["clips"] == 16);
  CHECK(full["folds"].size() == 3);  // walk, wave, squat (kick has no styled clip)

  // A damaged corpus (a NaN stored behind the library's back, hash made to match) fails
  // the export naming the clip, and writes nothing.
  const fs::path bad = tmp.path / "bad.db";
  fs::copy_file(db, bad);
  {
    auto c = corpus::Corpus::open(bad.string(), corpus::OpenMode::read_only);
    REQUIRE(c.ok());
    auto anim = c->load_animation(2);
    REQUIRE(anim.ok());
    anim->values[7] = std::numeric_limits<double>::quiet_NaN();
    std::string hex;
    for (const unsigned char b : corpus::encode_frames(*anim)) hex += "0123456789ABCDEF"[b >> 4], hex += "0123456789ABCDEF"[b & 15];
    test::exec_sql(bad, "UPDATE clips SET frames = X'" + hex + "', hash = '" + corpus::content_hash(*anim) + "' WHERE id = 2;");
  }
  const fs::path bad_out = tmp.path / "bad.npz";
  const test::CliRun refused = test::run_cli({"export", bad.string(), bad_out.string(), "--format", "npz"}, tmp.path / "bad");
  CHECK(refused.code == 1);
  CHECK_MESSAGE(refused.err.find("clip 2 (") != std::string::npos, refused.err);
  CHECK(refused.err.find("is not finite") != std::string::npos);
  CHECK_FALSE(fs::exists(bad_out));
}

TEST_CASE("export --format npz (Bandai): NumPy's FK, contacts, captured-only statistics and eval's family split agree with stylefill's") {
  const test::TempDir tmp("npz-bandai");
  const auto db = test::filled_bandai_corpus(tmp.path);
  if (!db) return;
  const auto py = npz_test::numpy_python();
  if (!py) return;
  const fs::path out = tmp.path / "bandai.npz";
  const test::CliRun ex = test::run_cli({"export", db->string(), out.string(), "--format", "npz", "--split", "family"},
                                        tmp.path / "export");
  REQUIRE_MESSAGE(ex.code == 0, ex.err);
  MESSAGE(ex.out);

  const nlohmann::json got = npz_test::check_npz(*py, *db, out, tmp.path);
  CHECK(got["clips"] == 300);
  CHECK(got["planted_fraction"].get<double>() > 0.3);
  CHECK(got["folds"].size() == 7);
  CHECK(got["folds"]["walk"]["test"] == 70);
  CHECK(got["folds"]["walk"]["partition"] == "dev");

  // The same corpus exported again: the same bytes.
  const fs::path again = tmp.path / "again.npz";
  REQUIRE(test::run_cli({"export", db->string(), again.string(), "--format", "npz", "--split", "family"}, tmp.path / "again").code == 0);
  CHECK(test::slurp(again) == test::slurp(out));
}
