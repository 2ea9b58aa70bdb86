// Change points (motion/segments.hpp) and the segmented transfer built on them: a clip
// made of two actions is cut near the join and each part gets its own action's style;
// a clip of one action is not cut and gets core exactly.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include <map>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "db_support.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/motion/segments.hpp"
#include "stylefill/motion/splice.hpp"
#include "transfer_support.hpp"
namespace fs = std::filesystem;

namespace {

Animation joined(const Animation& a, const Animation& b, int crossfade = 6) {
  auto j = splice(a, b, crossfade);
  if (!j.ok()) FAIL(j.error().to_string());
  return std::move(j).value();
}

// `a` with `degrees` added to every frame of the middle rotation channel of `joint`.
Animation leaned(Animation a, const std::string& joint, double degrees) {
  const int j = a.skeleton->find(joint);
  REQUIRE(j >= 0);
  for (double& v : a.channel(a.skeleton->channel_begin(j) + static_cast<int>(a.skeleton->channels(j).size()) - 2)) v += degrees;
  return a;
}

// The "lean" database: the walk's style leans the spine by `walk_degrees`, the squat's
// by `squat_degrees`.
std::vector<LibraryClip> lean_clips(double walk_degrees, double squat_degrees) {
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  return {lib(1, "walk", "neutral", walk), lib(2, "walk", "lean", leaned(walk, "Spine", walk_degrees)),
          lib(3, "squat", "neutral", squat), lib(4, "squat", "lean", leaned(squat, "Spine", squat_degrees))};
}

// Mean of (out − in) of the middle rotation channel of `joint` over frames [begin, end).
double mean_change(const Motion& out, const Motion& in, const std::string& joint, int begin, int end) {
  const Animation a = compose(out), b = compose(in);
  const int j = a.skeleton->find(joint);
  const int c = a.skeleton->channel_begin(j) + static_cast<int>(a.skeleton->channels(j).size()) - 2;
  double s = 0;
  for (int t = begin; t < end; ++t) s += a.channel(c)[t] - b.channel(c)[t];
  return s / (end - begin);
}

}  // namespace

TEST_CASE("change points: a walk joined to a squat is cut once near the join, and each action alone is not cut") {
  const Animation walk = action("walk", 4.0), squat = action("squat", 4.0);
  const auto both = motion_of(joined(walk, squat));
  const SegmentSettings st;
  const std::vector<int> cuts = change_points(*both, st);
  const int join = walk.frame_count - 3;
  MESSAGE("walk > squat: " << cuts.size() << " cuts, the first at " << (cuts.empty() ? -1 : cuts[0]) << ", join at " << join);
  // The strongest cut is the join, within 0.5 s; another, weaker one may follow.
  SegmentSettings one = st;
  one.max_segments = 2;
  const std::vector<int> strongest = change_points(*both, one);
  REQUIRE(strongest.size() == 1);
  CHECK(std::abs(strongest[0] - join) <= 15);
  CHECK(std::find(cuts.begin(), cuts.end(), strongest[0]) != cuts.end());
  CHECK(cuts.size() <= 2);
  CHECK(best_split(segment_features(*both, st), 0, both->frame_count, 30).explained >= st.threshold);
  for (const std::string name : {"walk", "squat", "wave", "march"}) {
    CAPTURE(name);
    const auto alone = motion_of(action(name, 8.0));
    const SplitCandidate c = best_split(segment_features(*alone, st), 0, alone->frame_count, 30);
    MESSAGE(name << " alone: the best split explains " << c.explained);
    CHECK(change_points(*alone, st).empty());
  }
  // Switched off, and cut on a grid instead.
  SegmentSettings off = st;
  off.max_segments = 1;
  CHECK(change_points(*both, off).empty());
  off = st;
  off.threshold = 1.0;
  CHECK(change_points(*both, off).empty());
  SegmentSettings grid = st;
  grid.fixed_seconds = 1.0;
  const auto eight = motion_of(action("walk", 8.0));
  CHECK(change_points(*eight, grid) == std::vector<int>{30, 60, 90, 120, 150, 180, 210});
  grid.max_segments = 3;
  CHECK(change_points(*eight, grid) == std::vector<int>{30, 60});
  // A remainder of exactly half a segment is a segment of its own; a shorter one is merged.
  grid.max_segments = 8;
  const auto longer_tail = motion_of(action("walk", 8.5));  // 255 frames: 8 × 30 + 15
  REQUIRE(longer_tail->frame_count == 255);
  CHECK(change_points(*longer_tail, grid) == std::vector<int>{30, 60, 90, 120, 150, 180, 210});  // 8 segments at most
  grid.max_segments = 20;
  CHECK(change_points(*longer_tail, grid).back() == 240);
  const auto short_tail = motion_of(action("walk", 8.4));  // 252 frames: the 12-frame tail joins the last segment
  CHECK(change_points(*short_tail, grid).back() == 210);
  // A shortest segment longer than half the clip leaves it whole.
  SegmentSettings longer = st;
  longer.min_seconds = 4.5;  // the clip is 7.8 s
  CHECK(change_points(*both, longer).empty());
}

TEST_CASE("slice_motion keeps the frames from begin to end of every signal") {
  const auto m = motion_of(joined(action("walk", 2.0), action("wave", 2.0)));
  const Motion s = slice_motion(*m, 10, 50);
  REQUIRE(s.frame_count == 40);
  REQUIRE(s.dof_count() == m->dof_count());
  for (int d = 0; d < m->dof_count(); ++d)
    for (int t = 0; t < 40; ++t) REQUIRE(s.dof(d)[t] == m->dof(d)[t + 10]);
  REQUIRE(s.fixed_channels == m->fixed_channels);
  for (std::size_t k = 0; k < s.fixed_channels.size(); ++k)
    for (int t = 0; t < 40; ++t) REQUIRE(s.fixed_value(k, t) == m->fixed_value(k, t + 10));
  for (int t = 0; t < 40; ++t) {
    REQUIRE(s.path_a[t] == m->path_a[t + 10]);
    REQUIRE(s.heading[t] == m->heading[t + 10]);
  }
}

TEST_CASE("segmented: each part of a walk-then-squat gets its own action's style, where core gives both one change") {
  // "lean": walk leans the spine +25°, squat −25°. The target is a walk, then a squat.
  const std::vector<LibraryClip> clips = lean_clips(25, -25);
  const Animation a = action("walk", 4.0, 30.0, 2), b = action("squat", 4.0, 30.0, 2);
  const auto target = motion_of(joined(a, b));
  const int join = a.frame_count - 3, T = target->frame_count;
  for (SourceSelection sel : {SourceSelection::power, SourceSelection::blend}) {
    CAPTURE(to_string(sel));
    TransferSettings st;
    st.foot_cleanup = false;
    st.selection = sel;
    st.method = Method::core;
    Engine core(clips, "lean", st);
    const Motion c = core.run(*target);
    st.method = Method::segmented;
    Engine seg(clips, "lean", st);
    const Motion s = seg.run(*target);
    // Away from the crossfade (0.5 s), each part's own lean.
    const double first = mean_change(s, *target, "Spine", 0, join - 15), second = mean_change(s, *target, "Spine", join + 15, T);
    const double core_first = mean_change(c, *target, "Spine", 0, join - 15), core_second = mean_change(c, *target, "Spine", join + 15, T);
    MESSAGE(to_string(sel) << ": spine lean change, walk part / squat part: segmented " << first << " / " << second << ", core "
                           << core_first << " / " << core_second);
    if (sel == SourceSelection::power) {
      CHECK(first == doctest::Approx(25).epsilon(0.1));
      CHECK(second == doctest::Approx(-25).epsilon(0.1));
    } else {
      CHECK(first > 5);
      CHECK(second < -5);
    }
    CHECK(core_first * core_second > 0);  // one whole-clip change: the same sign in both parts
    // No jump at the cut: the change moves at most 50° over the crossfade's 15 frames.
    double jump = 0;
    for (int d = 0; d < target->dof_count(); ++d)
      for (int t = 1; t < T; ++t)
        jump = std::max(jump, std::abs((s.dof(d)[t] - target->dof(d)[t]) - (s.dof(d)[t - 1] - target->dof(d)[t - 1])));
    CHECK(jump < 5.0);
  }
}

TEST_CASE("segmented: the crossfade's weights sum to one, so a style both actions share arrives whole at every frame") {
  // Both actions' styles lean the spine +25°: every segment's change is +25°, so the
  // change at every frame, inside the crossfade too, is +25° only if the weights sum to 1.
  const std::vector<LibraryClip> clips = lean_clips(25, 25);
  const auto target = motion_of(joined(action("walk", 4.0, 30.0, 2), action("squat", 4.0, 30.0, 2)));
  TransferSettings st;
  st.foot_cleanup = false;
  st.selection = SourceSelection::power;
  st.method = Method::segmented;
  REQUIRE(!change_points(*target, st.segments).empty());
  for (double crossfade : {0.0, 0.5, 1.0}) {
    CAPTURE(crossfade);
    st.segment_crossfade_seconds = crossfade;
    Engine seg(clips, "lean", st);
    const Motion s = seg.run(*target);
    double worst = 0;
    for (int t = 0; t < target->frame_count; ++t) worst = std::max(worst, std::abs(mean_change(s, *target, "Spine", t, t + 1) - 25.0));
    MESSAGE("crossfade " << crossfade << " s: the spine's change is within " << worst << "° of 25° at every frame");
    CHECK(worst < 0.5);  // measured 0.05-0.08°; weights summing to 0.9 anywhere would give 2.5°
  }
}

TEST_CASE("segmented: a target whose DOF layout differs from the database's is cut and stylized too") {
  // A joined walk and squat: the squat moves the root up and down, the procedural walk
  // does not, so the target has a root height DOF that the database's layout (its first
  // neutral clip's, the walk's) lacks. The database's spectra are then recomputed on the
  // target's layout with the caller's plans; each segment's own length gets the
  // workspace's.
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  const Animation both = joined(action("walk", 4.0, 30.0, 2), action("squat", 4.0, 30.0, 2));
  const auto target = motion_of(both);
  TransferSettings st;
  st.foot_cleanup = false;
  st.method = Method::segmented;
  Engine seg({lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", styled(walk, "proud")), lib(3, "squat", "neutral", squat),
              lib(4, "squat", "proud", styled(squat, "proud"))},
             "proud", st);
  REQUIRE(target->dof_count() != static_cast<int>(seg.db->layout().size()));
  REQUIRE(!change_points(*target, st.segments).empty());
  const Motion out = seg.run(*target);
  for (double v : out.values) REQUIRE(std::isfinite(v));
  double moved = 0;
  for (std::size_t i = 0; i < out.values.size(); ++i) moved = std::max(moved, std::abs(out.values[i] - target->values[i]));
  CHECK(moved > 1.0);
}

TEST_CASE("segmented: a clip of one segment is core bit for bit, and a source equal to its reference gives the input back") {
  const Animation walk = action("walk"), wave = action("wave", 3.3);
  TransferSettings st;
  st.foot_cleanup = false;
  const auto target = motion_of(action("squat", 3.7));
  Engine core({lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", styled(walk, "proud")), lib(3, "wave", "neutral", wave),
               lib(4, "wave", "proud", styled(wave, "proud"))},
              "proud", st);
  st.method = Method::segmented;
  Engine seg({lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", styled(walk, "proud")), lib(3, "wave", "neutral", wave),
              lib(4, "wave", "proud", styled(wave, "proud"))},
             "proud", st);
  REQUIRE(change_points(*target, st.segments).empty());
  CHECK(seg.run(*target).values == core.run(*target).values);
  auto out = stylize(*target, *seg.db, st, seg.plans, *seg.ws);
  REQUIRE(out.ok());
  CHECK(out->usage.segment_starts == std::vector<int>{0});

  // Identity on a clip that is cut: every segment's change is zero.
  Engine copy({lib(1, "walk", "neutral", walk), lib(2, "walk", "copy", walk), lib(3, "wave", "neutral", wave),
               lib(4, "wave", "copy", wave)},
              "copy", st);
  const auto two = motion_of(joined(action("walk", 4.0, 30.0, 2), action("squat", 4.0, 30.0, 2)));
  REQUIRE(!change_points(*two, st.segments).empty());
  const Motion same = copy.run(*two);
  double worst = 0;
  for (std::size_t i = 0; i < same.values.size(); ++i) worst = std::max(worst, std::abs(same.values[i] - two->values[i]));
  CHECK(worst < 1e-6);
}

TEST_CASE("segmented (Bandai): the 84-cell fill, where an uncut clip is core's bytes and a cut one records its segments") {
  const auto data = test::bandai_dir();
  if (!data) return;
  const test::TempDir tmp("segmented-bandai");
  const fs::path a = tmp.path / "core.db", b = tmp.path / "segmented.db";
  const test::CliRun imp = test::run_cli({"import", a.string(), data->string(), "--name-template",
                                          "dataset-1_{action}_{style}_{take}.bvh", "--neutral", "normal"},
                                         tmp.path / "log");
  REQUIRE_MESSAGE(imp.code == 0, imp.err);
  const fs::path one = tmp.path / "segmented-1-thread.db";
  fs::copy_file(a, b);
  fs::copy_file(a, one);
  REQUIRE(test::run_cli({"enhance", a.string(), "--quiet"}, tmp.path / "log").code == 0);
  const test::CliRun seg = test::run_cli({"enhance", b.string(), "--quiet", "--method", "segmented", "--threads", "2"}, tmp.path / "log");
  REQUIRE_MESSAGE(seg.code == 0, seg.err);
  // Segment lengths get their FFT plans per thread, on demand: the bytes do not depend on it.
  REQUIRE(test::run_cli({"enhance", one.string(), "--quiet", "--method", "segmented", "--threads", "1"}, tmp.path / "log").code == 0);
  CHECK(test::all_content_hashes(one) == test::all_content_hashes(b));
  auto ca = corpus::Corpus::open(a.string(), corpus::OpenMode::read_only);
  auto cb = corpus::Corpus::open(b.string(), corpus::OpenMode::read_only);
  REQUIRE(ca.ok());
  REQUIRE(cb.ok());
  const auto core_clips = ca->list_clips(), seg_clips = cb->list_clips();
  REQUIRE(core_clips.ok());
  REQUIRE(seg_clips.ok());
  std::map<std::string, std::string> core_hash;
  for (const auto& r : *core_clips)
    if (r.origin == corpus::Origin::generated) core_hash[r.action + "/" + r.style + "/" + r.take] = r.hash;
  int clips = 0, cut = 0, segments = 0;
  for (const auto& r : *seg_clips) {
    if (r.origin != corpus::Origin::generated) continue;
    ++clips;
    const std::string key = r.action + "/" + r.style + "/" + r.take;
    CAPTURE(key);
    REQUIRE(core_hash.count(key));
    auto p = cb->provenance(r.id);
    REQUIRE(p.ok());
    REQUIRE(p->has_value());
    const nlohmann::json& gen = (**p)["wasGeneratedBy"];
    CHECK(gen["method"] == "segmented");
    const auto starts = gen["segment_starts"].get<std::vector<int>>();
    REQUIRE(!starts.empty());
    CHECK(starts.front() == 0);
    CHECK(std::is_sorted(starts.begin(), starts.end()));
    CHECK(starts.back() < r.frame_count);
    segments += static_cast<int>(starts.size());
    if (starts.size() == 1) {
      CHECK(r.hash == core_hash.at(key));  // one segment: core exactly
    } else {
      ++cut;
      CHECK(r.hash != core_hash.at(key));
      for (std::size_t i = 1; i < starts.size(); ++i) CHECK(starts[i] - starts[i - 1] >= 15);  // 0.5 s at 30 fps
      CHECK(r.frame_count - starts.back() >= 15);
    }
  }
  MESSAGE("segmented fill: " << clips << " clips, " << cut << " cut, " << segments << " segments");
  CHECK(clips == 126);
  CHECK(cut > 0);  // the long kick, punch, slash and dance-short takes are cut
  CHECK(cut < clips);
  // The provenance with its segments passes the schema.
  corpus::ExportOptions eo;
  eo.generated_only = true;
  auto ex = corpus::export_corpus(*cb, (tmp.path / "export").string(), eo);
  REQUIRE(ex.ok());
  const std::string cmd = "/usr/bin/python3 " + test::shell_quote(STYLEFILL_SOURCE_DIR "/scripts/validate-json.py") + " " +
                          test::shell_quote(STYLEFILL_SOURCE_DIR "/schemas/provenance.schema.json") + " --manifest " +
                          test::shell_quote(ex->manifest_path) + " > " + test::shell_quote((tmp.path / "validate.log").string()) +
                          " 2>&1";
  CHECK_MESSAGE(std::system(cmd.c_str()) == 0, test::slurp(tmp.path / "validate.log"));
}
