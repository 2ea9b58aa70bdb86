// What a fill computes once and reuses across styles: partial FK (the feet and root of
// every frame), the target's spectra and change points (TargetAnalysis), and the
// neutral clips' spectra shared by the style databases (SpectrumCache). Each must give
// the numbers of computing afresh, and be ignored where it does not apply.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "stylefill/motion/fk.hpp"
#include "stylefill/library/synthesize.hpp"
#include "stylefill/motion/splice.hpp"
#include "stylefill/transfer/pipeline.hpp"
#include "stylefill/transfer/spectrum_cache.hpp"
#include "transfer_support.hpp"

namespace {

bool same_bits(std::span<const double> a, std::span<const double> b) {
  // memcmp of empty spans would take null pointers (UB even for 0 bytes).
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

std::vector<LibraryClip> reuse_clips() {
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  return {lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", styled(walk, "proud")),
          lib(3, "squat", "neutral", squat), lib(4, "squat", "proud", styled(squat, "proud"))};
}

// `m` without its DOF `label` ("LeftForeArm.log0"): a layout that lacks it (Bandai's
// differ so in the position channels a clip animates).
std::shared_ptr<const Motion> without_dof(std::shared_ptr<const Motion> m, const std::string& label) {
  Motion out = *m;
  int d = 0;
  while (d < out.dof_count() && out.dofs[d].label(*out.skeleton) != label) ++d;
  REQUIRE(d < out.dof_count());
  out.dofs.erase(out.dofs.begin() + d);
  const auto F = static_cast<std::ptrdiff_t>(out.frame_count);
  out.values.erase(out.values.begin() + d * F, out.values.begin() + (d + 1) * F);
  return std::make_shared<const Motion>(std::move(out));
}

// The proud database of `clips`.
std::shared_ptr<const StyleDb> proud_db(const std::vector<LibraryClip>& clips, const TransferSettings& st,
                                        spectral::FftPlans& plans) {
  auto built = StyleDb::build(clips, "neutral", "proud", st, plans);
  if (!built.ok()) FAIL(built.error().to_string());
  return *built;
}

Animation walk_then_squat() {
  auto j = splice(action("walk", 4.0), action("squat", 4.0), 6);
  if (!j.ok()) FAIL(j.error().to_string());
  return std::move(j).value();
}

}  // namespace

TEST_CASE("fk: world positions of a few joints are those of all joints for them and their ancestors, NaN elsewhere") {
  const Animation a = action("walk", 2.0);
  const Skeleton& sk = *a.skeleton;
  const int J = sk.joint_count(), foot = sk.find("LeftFoot");
  REQUIRE(foot > 0);
  const std::vector<Eigen::Vector3d> all = world_positions(a);
  const int wanted[] = {foot};
  const std::vector<Eigen::Vector3d> some = world_positions(a, wanted);
  REQUIRE(some.size() == all.size());
  std::vector<char> on_chain(J, 0);
  for (int j : ancestor_chain(sk, foot)) on_chain[j] = 1;
  int computed = 0, left_out = 0;
  for (int f = 0; f < a.frame_count; ++f)
    for (int j = 0; j < J; ++j) {
      const Eigen::Vector3d& p = some[static_cast<std::size_t>(f) * J + j];
      if (on_chain[j]) {
        CHECK(p == all[static_cast<std::size_t>(f) * J + j]);  // bit for bit
        computed += f == 0;
      } else {
        CHECK(std::isnan(p.x()));
        left_out += f == 0;
      }
    }
  CHECK(computed >= 3);
  CHECK(left_out >= J / 3);  // the arms, spine and head are not computed
}

TEST_CASE("spectrum cache: a second database reads the neutral clips' spectra and gets the numbers of computing them") {
  TransferSettings st;
  spectral::FftPlans plans;
  const std::vector<LibraryClip> clips = reuse_clips();
  SpectrumCache cache;
  auto fresh = StyleDb::build(clips, "neutral", "proud", st, plans);
  auto first = StyleDb::build(clips, "neutral", "proud", st, plans, &cache);
  REQUIRE(fresh.ok());
  REQUIRE(first.ok());
  CHECK(cache.size() == 2);  // the neutral clips only
  auto second = StyleDb::build(clips, "neutral", "proud", st, plans, &cache);
  REQUIRE(second.ok());
  const StyleDb &a = **fresh, &b = **second;
  REQUIRE(a.clips().size() == b.clips().size());
  int shared = 0;
  for (int c = 0; c < static_cast<int>(a.clips().size()); ++c) {
    CHECK(same_bits(a.clip_spectrum_of(c).R, b.clip_spectrum_of(c).R));
    CHECK(a.clip_spectrum_of(c).A.empty());  // the databases keep no phases
    CHECK(b.clip_spectrum_of(c).A.empty());
    CHECK(a.clip_power_of(c) == b.clip_power_of(c));
    shared += &b.clip_spectrum_of(c) == &(*first)->clip_spectrum_of(c);
  }
  CHECK(shared == 2);  // the second database holds the first one's neutral spectra

  // The same id with another Motion object (decomposed again, other frames) misses.
  std::vector<LibraryClip> changed = clips;
  changed[0].motion = motion_of(action("walk", 3.0));
  auto third = StyleDb::build(changed, "neutral", "proud", st, plans, &cache);
  REQUIRE(third.ok());
  int walk = -1;
  for (int c = 0; c < static_cast<int>((*third)->clips().size()); ++c)
    if ((*third)->clips()[c].id == 1) walk = c;
  REQUIRE(walk >= 0);
  CHECK((*third)->clip_spectrum_of(walk).n == changed[0].motion->frame_count);
}

TEST_CASE("style database: a clip's spectrum has no phases, and the amplitudes and means of one that has") {
  TransferSettings st;
  spectral::FftPlans plans;
  const std::vector<LibraryClip> clips = reuse_clips();
  const std::shared_ptr<const StyleDb> built = proud_db(clips, st, plans);
  const StyleDb& db = *built;
  spectral::FftScratch scratch(plans.max_length());
  int styled = 0;
  for (int c = 0; c < static_cast<int>(db.clips().size()); ++c) {
    const ClipSpectrum& kept = db.clip_spectrum_of(c);
    const ClipSpectrum full = clip_spectrum(*db.clips()[c].motion, db.layout(), plans, scratch);
    CHECK(same_bits(kept.R, full.R));
    CHECK(same_bits(kept.mean, full.mean));
    CHECK(kept.A.empty());  // a target's phases are prepare_target's
    styled += db.clips()[c].style == "proud";
  }
  CHECK(styled == 2);
  // A clip whose mean is negative somewhere: the DC sign comes through without phases.
  const ClipSpectrum no_phases = clip_spectrum(*clips[1].motion, db.layout(), plans, scratch, false);
  const ClipSpectrum with = clip_spectrum(*clips[1].motion, db.layout(), plans, scratch);
  CHECK(same_bits(no_phases.mean, with.mean));
  CHECK(std::any_of(with.mean.begin(), with.mean.end(), [](double m) { return m < 0; }));
}

TEST_CASE("style database: every pair's posture (and ratio, when read) is summed into its group once, for the core blend") {
  TransferSettings st;
  st.ac = AcPolicy::ratio;  // a policy that reads the ratios: the groups sum them
  spectral::FftPlans plans;
  const std::vector<LibraryClip> clips = reuse_clips();
  const std::shared_ptr<const StyleDb> built = proud_db(clips, st, plans);
  const StyleDb& db = *built;
  const PairGroups* groups = db.pair_groups(st.ratio_prior, true);
  REQUIRE(groups);
  CHECK(groups->ratios);
  // The bits of grouping every pair's pair_delta, held at once.
  const Motion& on_layout = *db.clips()[db.pairs().front().neutral].motion;
  std::vector<const ClipSpectrum*> ptrs;
  for (std::size_t c = 0; c < db.clips().size(); ++c) ptrs.push_back(&db.clip_spectrum_of(static_cast<int>(c)));
  const PairGroups want = group_pairs(ptrs, db.pair_indices(), pair_postures(ptrs, db.pair_indices(), on_layout, st.ratio_prior));
  CHECK(groups->neutral == want.neutral);
  CHECK(groups->group_of_pair == want.group_of_pair);
  CHECK(groups->pairs_in == want.pairs_in);
  CHECK(groups->present == want.present);
  CHECK(same_bits(groups->count, want.count));
  CHECK(same_bits(groups->log_ratio, want.log_ratio));
  CHECK(same_bits(groups->dir, want.dir));
  CHECK(same_bits(groups->length, want.length));
  CHECK(same_bits(groups->length_count, want.length_count));
  CHECK(groups->sets == want.sets);
  CHECK(groups->set_of_styled == want.set_of_styled);
  CHECK(std::any_of(want.dir.begin(), want.dir.end(), [](double x) { return x != 0; }));  // not vacuous
  CHECK(db.pair_groups(st.ratio_prior + 0.25, true) == nullptr);  // another prior groups its own
  CHECK(db.pair_groups(st.ratio_prior + 0.25, false) == groups);   // unless the job reads no ratio
  {
    // Eq. 5 as printed reads no ratio: its database sums none (no log per pair and DOF),
    // serves a job of any prior that reads none, and one that reads them groups its own.
    TransferSettings eq5 = st;
    eq5.ac = AcPolicy::eq5;
    const std::shared_ptr<const StyleDb> plain = proud_db(clips, eq5, plans);
    const PairGroups* without = plain->pair_groups(eq5.ratio_prior + 0.25, false);
    REQUIRE(without);
    CHECK_FALSE(without->ratios);
    CHECK(without->log_ratio.empty());
    CHECK(same_bits(without->dir, want.dir));
    CHECK(same_bits(without->count, want.count));
    CHECK(plain->pair_groups(eq5.ratio_prior, true) == nullptr);
    Engine with_ratios(clips, "proud", st), eq5_db(clips, "proud", eq5);
    eq5_db.st = st;  // reads ratios from a database that has none: grouped per target
    const auto target = motion_of(action("walk", 4.4));
    CHECK(same_bits(with_ratios.run(*target).values, eq5_db.run(*target).values));
  }
  // A core stylize that reads them gives the bits of one that computes them per target:
  // the second database was built with another prior, so the job's finds none there.
  Engine reads(clips, "proud", st);
  TransferSettings other = st;
  other.ratio_prior = st.ratio_prior + 0.25;
  Engine computes(clips, "proud", other);
  computes.st = st;
  REQUIRE(reads.db->pair_groups(st.ratio_prior, true));
  REQUIRE_FALSE(computes.db->pair_groups(st.ratio_prior, true));
  const auto target = motion_of(action("walk", 4.4));
  const Motion a = reads.run(*target), b = computes.run(*target);
  CHECK(same_bits(a.values, b.values));
  CHECK_FALSE(same_bits(a.values, target->values));  // the style changed something
  TransferSettings windowed = st;
  windowed.method = Method::windowed;
  auto wdb = StyleDb::build(clips, "neutral", "proud", windowed, plans);
  REQUIRE(wdb.ok());
  CHECK_FALSE((*wdb)->pair_groups(st.ratio_prior, false));  // windowed never reads them
}

TEST_CASE("style database: a target on other DOFs reads a view made once per layout, with the numbers of recomputing") {
  TransferSettings st;
  spectral::FftPlans plans;
  std::vector<LibraryClip> clips = reuse_clips();
  // The layout is the first neutral clip's (by action: squat). Without a DOF of its left
  // forearm the layout lacks one the walk target has; the target lacks one of the right
  // knee's, which the layout has.
  REQUIRE(clips[2].action == "squat");
  clips[2].motion = without_dof(clips[2].motion, "LeftForeArm.log0");
  auto built = StyleDb::build(clips, "neutral", "proud", st, plans);
  REQUIRE(built.ok());
  const StyleDb& db = **built;
  const auto target = without_dof(motion_of(action("walk", 4.4)), "RightLeg.log1");
  auto lacks = [](const std::vector<DofInfo>& a, const std::vector<DofInfo>& b) {
    return std::any_of(a.begin(), a.end(), [&](const DofInfo& d) { return std::find(b.begin(), b.end(), d) == b.end(); });
  };
  REQUIRE(lacks(target->dofs, db.layout()));
  REQUIRE(lacks(db.layout(), target->dofs));
  const auto view = db.on_layout(target->dofs, st.ratio_prior, plans);
  REQUIRE(view);
  CHECK(db.on_layout(target->dofs, st.ratio_prior, plans) == view);  // made once
  CHECK(db.on_layout(target->dofs, st.ratio_prior + 0.25, plans) == view);  // Eq. 5 reads no ratio: any prior's
  spectral::FftScratch scratch(plans.max_length());
  std::vector<ClipSpectrum> full;
  for (const LibraryClip& c : db.clips()) full.push_back(clip_spectrum(*c.motion, target->dofs, plans, scratch));
  REQUIRE(view->spectra.size() == full.size());
  for (std::size_t c = 0; c < full.size(); ++c) {
    const ClipSpectrum& v = view->spectra[c];
    REQUIRE(v.rows.size() == full[c].present.size());
    CHECK(v.R.empty());  // the view references its database's rows
    for (int d = 0; d < static_cast<int>(v.rows.size()); ++d) CHECK(same_bits(v.amplitudes(d), full[c].amplitudes(d)));
    CHECK(same_bits(view->spectra[c].mean, full[c].mean));
    CHECK(view->spectra[c].present == full[c].present);
    CHECK(view->spectra[c].A.empty());
  }
  // Its groups are those of the recomputed spectra's postures, bit for bit (without
  // ratios, as the database's: Eq. 5 reads none).
  std::vector<const ClipSpectrum*> ptrs;
  for (const ClipSpectrum& cs : full) ptrs.push_back(&cs);
  const PairGroups want =
      group_pairs(ptrs, db.pair_indices(), pair_postures(ptrs, db.pair_indices(), *target, st.ratio_prior), false);
  CHECK_FALSE(view->groups.ratios);
  CHECK(view->groups.neutral == want.neutral);
  CHECK(view->groups.group_of_pair == want.group_of_pair);
  CHECK(view->groups.present == want.present);
  CHECK(same_bits(view->groups.count, want.count));
  CHECK(same_bits(view->groups.log_ratio, want.log_ratio));
  CHECK(same_bits(view->groups.dir, want.dir));
  CHECK(same_bits(view->groups.length, want.length));
  CHECK(same_bits(view->groups.length_count, want.length_count));
  CHECK(view->groups.sets == want.sets);
  {
    // A database whose ac_policy reads ratios: its views sum them, one per prior.
    TransferSettings scaled = st;
    scaled.ac = AcPolicy::ratio;
    auto with = StyleDb::build(clips, "neutral", "proud", scaled, plans);
    REQUIRE(with.ok());
    const auto rview = (*with)->on_layout(target->dofs, st.ratio_prior, plans);
    CHECK(rview->groups.ratios);
    CHECK((*with)->on_layout(target->dofs, st.ratio_prior + 0.25, plans) != rview);
    const PairGroups rwant =
        group_pairs(ptrs, db.pair_indices(), pair_postures(ptrs, db.pair_indices(), *target, st.ratio_prior), true);
    CHECK(same_bits(rview->groups.log_ratio, rwant.log_ratio));
    CHECK(std::any_of(rwant.log_ratio.begin(), rwant.log_ratio.end(), [](double x) { return x != 0; }));
  }
  // Stylizing the target twice makes one view and changes the target.
  Engine e(clips, "proud", st);
  CHECK(e.db->layout_views() == 0);
  const Motion out = e.run(*target);
  CHECK(e.db->layout_views() == 1);
  CHECK(same_bits(e.run(*target).values, out.values));
  CHECK(e.db->layout_views() == 1);
  CHECK_FALSE(same_bits(out.values, target->values));
}

TEST_CASE("style database: clips that bring their spectra instead of their DOFs give the same bits, their views read "
          "those spectra, and what they do not hold is refused") {
  TransferSettings st;
  std::vector<LibraryClip> clips = reuse_clips();
  clips[2].motion = without_dof(clips[2].motion, "LeftForeArm.log0");  // the layout lacks a DOF of the walk's
  const Animation walk = action("walk", 4.4);
  const std::vector<int> frames{walk.frame_count};
  auto full = library::StyleSynthesizer::build(clips, "neutral", "proud", st, frames, 2);
  REQUIRE(full.ok());
  auto prepared = prepare_target(std::make_shared<const Animation>(walk), st, (*full)->db().reference());
  REQUIRE(prepared.ok());
  // The styled clips keep their spectra on the database's layout and on the target's
  // DOFs the layout lacks.
  std::vector<const LibraryClip*> all;
  for (const LibraryClip& c : clips) all.push_back(&c);
  SpectraLayouts on{StyleDb::layout_of(all, "neutral", "proud"), {}};
  CHECK(on.layout == (*full)->db().layout());
  for (const DofInfo& d : prepared->motion->dofs)
    if (std::find(on.layout.begin(), on.layout.end(), d) == on.layout.end()) on.extra.push_back(d);
  REQUIRE_FALSE(on.extra.empty());
  auto kept_with = [&](const SpectraLayouts& layouts) {
    std::vector<LibraryClip> out = clips;
    std::vector<LibraryClip*> styled;
    for (LibraryClip& c : out)
      if (c.style == "proud") styled.push_back(&c);
    spectral::FftPlans plans;
    keep_spectra(styled, layouts, plans, 2);
    return out;
  };
  const std::vector<LibraryClip> kept = kept_with(on);
  for (std::size_t c = 0; c < kept.size(); ++c) {
    CAPTURE(kept[c].name);
    const bool styled = kept[c].style == "proud";
    CHECK(kept[c].motion->values.empty() == styled);  // the styled clips' DOFs are gone
    CHECK((kept[c].spectra != nullptr) == styled);
    CHECK(kept[c].motion->dofs == clips[c].motion->dofs);  // their shape stays
    CHECK(kept[c].motion->frame_count == clips[c].motion->frame_count);
  }
  auto lean = library::StyleSynthesizer::build(kept, "neutral", "proud", st, frames, 2);
  REQUIRE(lean.ok());
  const StyleDb& db = (*lean)->db();
  CHECK(db.serves(prepared->motion->dofs));
  const transfer::PreparedTarget* one[] = {&*prepared};
  const auto a = (*full)->run(one), b = (*lean)->run(one);
  REQUIRE(a[0].ok());
  REQUIRE(b[0].ok());
  CHECK(same_bits(a[0]->animation.values, b[0]->animation.values));
  CHECK(same_bits(a[0]->usage.clip_share, b[0]->usage.clip_share));
  // The view reads the kept clips' rows, and computes only the others'.
  spectral::FftPlans view_plans;
  for (const LibraryClip& c : db.clips()) view_plans.prepare(c.motion->frame_count);
  const auto view = db.on_layout(prepared->motion->dofs, st.ratio_prior, view_plans);
  REQUIRE(view);
  for (std::size_t c = 0; c < db.clips().size(); ++c) CHECK(view->extra[c].R.empty() == (db.clips()[c].spectra != nullptr));
  // Spectra kept without the target's extra DOF: the target is refused, by run() and by
  // stylize() for core and segmented; a target on the layout is not.
  auto short_db = library::StyleSynthesizer::build(kept_with({on.layout, {}}), "neutral", "proud", st, frames, 2);
  REQUIRE(short_db.ok());
  CHECK_FALSE((*short_db)->db().serves(prepared->motion->dofs));
  CHECK((*short_db)->db().serves((*short_db)->db().layout()));
  CHECK((*full)->db().serves(prepared->motion->dofs));
  CHECK((*short_db)->db().on_layout(prepared->motion->dofs, st.ratio_prior, view_plans) == nullptr);
  const auto refused = (*short_db)->run(one);
  REQUIRE_FALSE(refused[0].ok());
  CHECK(refused[0].error().message.find("spectra") != std::string::npos);
  for (const Method m : {Method::core, Method::segmented}) {
    TransferSettings with = st;
    with.method = m;
    spectral::FftPlans plans;
    plans.prepare(walk.frame_count);
    for (const LibraryClip& c : db.clips()) plans.prepare(c.motion->frame_count);
    Workspace ws((*short_db)->db(), plans, with);
    const auto r = stylize(*prepared->motion, (*short_db)->db(), with, plans, ws);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().message.find("spectra") != std::string::npos);
  }
  // Such a database serves the core blend only, and spectra kept on another layout than
  // the database's are refused.
  TransferSettings ranked = st;
  ranked.selection = SourceSelection::power;
  CHECK_FALSE(db.check_settings(ranked).ok());
  TransferSettings windowed = st;
  windowed.method = Method::windowed;
  spectral::FftPlans plans;
  const auto no_windows = StyleDb::build(kept, "neutral", "proud", windowed, plans);
  REQUIRE_FALSE(no_windows.ok());
  CHECK(no_windows.error().message.find("windowed") != std::string::npos);
  const auto elsewhere = StyleDb::build(kept_with({prepared->motion->dofs, {}}), "neutral", "proud", st, plans);
  REQUIRE_FALSE(elsewhere.ok());
  CHECK(elsewhere.error().message.find("another layout") != std::string::npos);
}

TEST_CASE("target analysis: a target whose clip a database spectrum cached without phases gets its own, with them") {
  TransferSettings st;
  Engine e(reuse_clips(), "proud", st);
  const Animation walk = action("walk", 4.0);
  e.plans.prepare(walk.frame_count);
  auto fresh = prepare_target(std::make_shared<const Animation>(walk), st, e.db->reference(), nullptr, &e.plans);
  REQUIRE(fresh.ok());
  REQUIRE(fresh->spectrum->has_phases());
  // The cache holds the clip's spectrum on its own DOFs without phases, as a database
  // on that layout keeps it.
  SpectrumCache cache;
  spectral::FftScratch scratch(e.plans.max_length());
  cache.put(fresh->motion, fresh->motion->dofs,
            std::make_shared<const ClipSpectrum>(clip_spectrum(*fresh->motion, fresh->motion->dofs, e.plans, scratch, false)));
  auto cached =
      prepare_target(std::make_shared<const Animation>(walk), st, e.db->reference(), fresh->motion, &e.plans, &cache);
  REQUIRE(cached.ok());
  REQUIRE(cached->spectrum->has_phases());
  CHECK(same_bits(cached->spectrum->R, fresh->spectrum->R));
  CHECK(same_bits(cached->spectrum->A, fresh->spectrum->A));
  CHECK(cache.find(fresh->motion, fresh->motion->dofs) == cached->spectrum);  // and it replaces the phase-less one
}

TEST_CASE("target analysis: a prepared target stylizes to the bytes of an unprepared one, for core and segmented") {
  // Core on a joined clip, segmented on it (cut: the change points are reused) and on a
  // single walk (not cut: the whole-clip spectra are).
  struct Case {
    Method method;
    bool joined;
    std::size_t segments;  // segment_starts: none for core, 1 uncut, at least 2 cut
  };
  for (const Case k : {Case{Method::core, true, 0}, Case{Method::segmented, true, 2}, Case{Method::segmented, false, 1}}) {
    CAPTURE(static_cast<int>(k.method));
    CAPTURE(k.joined);
    TransferSettings st;
    st.method = k.method;
    Engine e(reuse_clips(), "proud", st);
    const Animation target = k.joined ? walk_then_squat() : action("walk", 4.0);
    e.plans.prepare(target.frame_count);
    Workspace ws(*e.db, e.plans, st);
    auto plain = stylize_clip(target, *e.db, st, e.plans, ws);
    SpectrumCache cache;
    auto prepared =
        prepare_target(std::make_shared<const Animation>(target), st, e.db->reference(), nullptr, &e.plans, &cache);
    REQUIRE(plain.ok());
    REQUIRE(prepared.ok());
    REQUIRE(prepared->spectrum != nullptr);
    CHECK(cache.find(prepared->motion, prepared->motion->dofs) == prepared->spectrum);  // kept for the databases
    CHECK(prepared->change_points.has_value() == (k.method == Method::segmented));
    if (k.segments < 2) CHECK(plain->usage.segment_starts.size() == k.segments);
    else CHECK(plain->usage.segment_starts.size() >= k.segments);  // cut at least once
    auto reused = stylize_clip(*prepared, *e.db, st, e.plans, ws);
    REQUIRE(reused.ok());
    CHECK(same_bits(plain->animation.values, reused->animation.values));
    CHECK(plain->usage.segment_starts == reused->usage.segment_starts);
    CHECK(plain->metrics.skate_clean == reused->metrics.skate_clean);
    CHECK(plain->metrics.max_root_path_deviation == reused->metrics.max_root_path_deviation);
  }
}

TEST_CASE("target analysis: the given spectrum is what core reads, and a windowed fill prepares none") {
  TransferSettings st;
  Engine e(reuse_clips(), "proud", st);
  const auto target = motion_of(action("walk", 4.0));
  e.plans.prepare(target->frame_count);
  Workspace ws(*e.db, e.plans, st);
  spectral::FftScratch scratch(e.plans.max_length());
  // The spectra of another walk of the same length and DOFs: core must follow them
  // (Eq. 5 starts from the given amplitudes and phases), so the output changes.
  const auto other = motion_of(styled(action("walk", 4.0), "proud"));
  REQUIRE(other->frame_count == target->frame_count);
  const ClipSpectrum decoy = clip_spectrum(*other, target->dofs, e.plans, scratch);
  TargetAnalysis given;
  given.spectrum = &decoy;
  auto plain = stylize(*target, *e.db, st, e.plans, ws);
  auto fooled = stylize(*target, *e.db, st, e.plans, ws, given);
  REQUIRE(plain.ok());
  REQUIRE(fooled.ok());
  CHECK_FALSE(same_bits(plain->motion.values, fooled->motion.values));

  TransferSettings win;
  win.method = Method::windowed;
  auto prepared = prepare_target(std::make_shared<const Animation>(action("walk", 4.0)), win, e.db->reference(), nullptr,
                                 &e.plans);
  REQUIRE(prepared.ok());
  CHECK(prepared->spectrum == nullptr);
  CHECK_FALSE(prepared->change_points.has_value());
}

TEST_CASE("target analysis: given change points are used only with the settings they were found with") {
  TransferSettings st;
  st.method = Method::segmented;
  Engine e(reuse_clips(), "proud", st);
  const auto target = motion_of(action("walk", 4.0));  // one action: not cut
  e.plans.prepare(target->frame_count);
  Workspace ws(*e.db, e.plans, st);
  const std::vector<int> planted = {40};
  TargetAnalysis given;
  given.change_points = &planted;
  given.segments = st.segments;
  auto used = stylize(*target, *e.db, st, e.plans, ws, given);
  REQUIRE(used.ok());
  CHECK(used->usage.segment_starts == std::vector<int>{0, 40});
  given.segments.threshold = 0.5;  // found with other settings: recomputed
  auto ignored = stylize(*target, *e.db, st, e.plans, ws, given);
  REQUIRE(ignored.ok());
  CHECK(ignored->usage.segment_starts == std::vector<int>{0});

  // A spectrum of another clip is refused, not used.
  const auto other = motion_of(action("walk", 3.0));
  e.plans.prepare(other->frame_count);
  spectral::FftScratch scratch(e.plans.max_length());
  const ClipSpectrum wrong = clip_spectrum(*other, other->dofs, e.plans, scratch);
  TargetAnalysis bad;
  bad.spectrum = &wrong;
  Workspace ws2(*e.db, e.plans, st);
  auto refused = stylize(*target, *e.db, st, e.plans, ws2, bad);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("target spectrum") != std::string::npos);
}

TEST_CASE("core blend: targets blended at once get the bits each gets alone, and a fill's chunks change no clip") {
  TransferSettings st;
  // Two neutral takes of the same length per action, so the blend sums clips of one
  // length before resampling them.
  std::vector<LibraryClip> clips = reuse_clips();
  clips.push_back(lib(5, "walk", "neutral", action("walk", 4.0, 30.0, 2)));
  clips.push_back(lib(6, "squat", "neutral", action("squat", 3.7, 30.0, 2)));
  clips[4].take = clips[5].take = "2";
  Engine e(clips, "proud", st);
  // Targets of several lengths (two of one length), one on other DOFs than the database's.
  std::vector<std::shared_ptr<const Motion>> motions;
  int take = 0;
  for (double seconds : {3.0, 4.4, 4.4, 5.1, 3.3}) motions.push_back(motion_of(action("march", seconds, 30.0, ++take)));
  motions.push_back(without_dof(motion_of(action("march", 4.0)), "LeftForeArm.log0"));
  REQUIRE(motions.back()->dofs != e.db->layout());
  std::vector<const Motion*> all;
  std::vector<const ClipSpectrum*> none;
  for (const auto& m : motions) {
    e.plans.prepare(m->frame_count);
    all.push_back(m.get());
    none.push_back(nullptr);
  }
  Workspace ws(*e.db, e.plans, st);
  const std::vector<CoreBlend> together = blend_core(all, none, *e.db, st, e.plans, e.plans, ws);
  REQUIRE(together.size() == all.size());
  for (std::size_t t = 0; t < all.size(); ++t) {
    CAPTURE(t);
    const std::vector<CoreBlend> alone =
        blend_core(std::span<const Motion* const>(&all[t], 1), std::span<const ClipSpectrum* const>(&none[t], 1), *e.db, st,
                   e.plans, e.plans, ws);
    CHECK(same_bits(together[t].delta.dR, alone[0].delta.dR));
    CHECK(same_bits(together[t].delta.dmu, alone[0].delta.dmu));
    CHECK(same_bits(together[t].share, alone[0].share));
    // And stylize's own blend, through the same path: the same output.
    TargetAnalysis given;
    given.blend = &together[t];
    const auto with = stylize(*all[t], *e.db, st, e.plans, ws, given), without = stylize(*all[t], *e.db, st, e.plans, ws);
    REQUIRE(with.ok());
    REQUIRE(without.ok());
    CHECK(same_bits(with->motion.values, without->motion.values));
    CHECK(same_bits(with->usage.clip_share, without->usage.clip_share));
  }
  REQUIRE(all[1]->frame_count == all[2]->frame_count);
  CHECK_FALSE(same_bits(together[1].delta.dR, together[2].delta.dR));  // two takes of one length differ
  // The synthesizer stylizes prepared targets a chunk of blends at a time: each clip as
  // the one-by-one path gives it (more targets than a chunk).
  std::vector<Animation> targets;
  std::vector<int> frames;
  for (int k = 0; k < library::StyleSynthesizer::kBlendChunk + 3; ++k) {
    targets.push_back(action("march", 3.0 + 0.25 * (k % 5), 30.0, k + 1));  // pairs of one length, each its own
    frames.push_back(targets.back().frame_count);
  }
  auto synth = library::StyleSynthesizer::build(clips, "neutral", "proud", st, frames, 2);
  REQUIRE(synth.ok());
  (*synth)->set_blend_chunk_bytes(0);  // chunk this small database too
  std::vector<PreparedTarget> prepared;
  for (const Animation& a : targets) {
    auto p = prepare_target(std::make_shared<const Animation>(a), st, (*synth)->db().reference());
    REQUIRE(p.ok());
    prepared.push_back(std::move(*p));
  }
  std::vector<const PreparedTarget*> ptrs;
  for (const PreparedTarget& p : prepared) ptrs.push_back(&p);
  const auto chunked = (*synth)->run(ptrs);
  const auto one_by_one = (*synth)->run(targets);
  REQUIRE(chunked.size() == one_by_one.size());
  for (std::size_t i = 0; i < chunked.size(); ++i) {
    REQUIRE(chunked[i].ok());
    REQUIRE(one_by_one[i].ok());
    CHECK(same_bits(chunked[i]->animation.values, one_by_one[i]->animation.values));
    CHECK(same_bits(chunked[i]->usage.clip_share, one_by_one[i]->usage.clip_share));
  }
}
