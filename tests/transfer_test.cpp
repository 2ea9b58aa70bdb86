// Transfer invariants (issue: spectral engine): identity when source equals
// reference, output real/finite with the target's path, phase preserved, the exact
// phase solver reaches Eq. 8's minimum, and ground truth between procedural actions.
#include <doctest/doctest.h>

#include "stylefill/transfer/grouped_blend.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/procedural.hpp"
#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/spectral/power.hpp"
#include "stylefill/transfer/settings_json.hpp"
#include "stylefill/transfer/style_delta.hpp"
#include "stylefill/transfer/stylize.hpp"
#include "cli_support.hpp"
#include "support.hpp"
#include "transfer_support.hpp"

using namespace stylefill;
using namespace stylefill::motion;
using namespace stylefill::transfer;
namespace fs = std::filesystem;

namespace {

double max_dof_diff(const Motion& a, const Motion& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i) worst = std::max(worst, std::abs(a.values[i] - b.values[i]));
  return worst;
}

// RMS over DOFs and frames.
double rms_diff(const Motion& a, const Motion& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i) s += (a.values[i] - b.values[i]) * (a.values[i] - b.values[i]);
  return std::sqrt(s / a.values.size());
}

}  // namespace

TEST_CASE("transfer: source equal to reference leaves the target unchanged (all methods)") {
  const Animation walk = action("walk");
  const Animation wave = action("wave", 3.3);
  struct Case {
    Method method;
    SourceSelection selection;
  };
  for (const Case c : {Case{Method::core, SourceSelection::blend}, Case{Method::core, SourceSelection::power},
                       Case{Method::windowed, SourceSelection::power}, Case{Method::generalized, SourceSelection::power},
                       Case{Method::segmented, SourceSelection::blend}, Case{Method::segmented, SourceSelection::power}}) {
    const Method method = c.method;
    CAPTURE(to_string(method));
    CAPTURE(to_string(c.selection));
    TransferSettings st;
    st.method = method;
    // "copy" is the neutral clip itself: R^s = R^r everywhere (two actions, so the
    // blended source selection has something to work with). The
    // amplitude ratio is then 1.
    st.selection = c.selection;
    if (method == Method::core || method == Method::segmented) st.ac = AcPolicy::ratio;
    const Animation squat = action("squat");
    Engine e({lib(1, "walk", "neutral", walk), lib(2, "walk", "copy", walk), lib(3, "squat", "neutral", squat),
              lib(4, "squat", "copy", squat)},
             "copy", st);
    const auto target = motion_of(wave);
    const Motion out = e.run(*target);
    CHECK(max_dof_diff(out, *target) < test::tolerances()["identity_max_abs"].get<double>());
  }
}

TEST_CASE("transfer: output is finite, keeps frame count, root path, heading and bone lengths") {
  const Animation walk = action("walk"), march = action("march", 5.0);
  for (Method method : {Method::core, Method::windowed, Method::generalized, Method::segmented}) {
    CAPTURE(to_string(method));
    TransferSettings st;
    st.method = method;
    Engine e({lib(1, "walk", "neutral", walk), lib(2, "walk", "angry", styled(walk, "angry"))}, "angry", st);
    const auto target = motion_of(march);
    const Motion out = e.run(*target);
    CHECK(out.frame_count == target->frame_count);
    for (double v : out.values) REQUIRE(std::isfinite(v));
    CHECK(out.path_a == target->path_a);
    CHECK(out.path_b == target->path_b);
    CHECK(out.heading == target->heading);
    CHECK(rms_diff(out, *target) > 0.5);  // something was transferred
    const Animation anim = compose(out);
    auto back = decompose(anim);
    REQUIRE(back.ok());
    for (int f = 0; f < out.frame_count; ++f) {
      REQUIRE(std::abs(back->path_a[f] - target->path_a[f]) < 1e-9);
      REQUIRE(std::abs(back->heading[f] - target->heading[f]) < 1e-7);
    }
    const auto p0 = world_positions(march), p1 = world_positions(anim);
    const int J = anim.skeleton->joint_count();
    for (int j = 1; j < J; ++j) {
      const int p = anim.skeleton->parent(j);
      const double l0 = (p0[j] - p0[p]).norm();
      for (int f = 0; f < anim.frame_count; ++f) REQUIRE(std::abs((p1[f * J + j] - p1[f * J + p]).norm() - l0) < 1e-9);
    }
  }
}

TEST_CASE("transfer: the core method keeps phase (cross-correlation peaks at lag 0)") {
  const Animation walk = action("walk"), march = action("march", 5.0);
  TransferSettings st;
  st.method = Method::core;
  Engine e({lib(1, "walk", "neutral", walk), lib(2, "walk", "angry", styled(walk, "angry"))}, "angry", st);
  const auto target = motion_of(march);
  const Motion out = e.run(*target);
  const int T = out.frame_count;
  int checked = 0;
  for (int d = 0; d < out.dof_count(); ++d) {
    const auto a = target->dof(d), b = out.dof(d);
    double ma = 0, mb = 0, va = 0;
    for (int t = 0; t < T; ++t) ma += a[t] / T, mb += b[t] / T;
    for (int t = 0; t < T; ++t) va += (a[t] - ma) * (a[t] - ma);
    if (va / T < 1.0) continue;  // DOFs that barely move have no meaningful phase
    auto xcorr = [&](int lag) {
      double s = 0;
      for (int t = 0; t < T; ++t) s += (a[t] - ma) * (b[(t + lag + T) % T] - mb);  // circular, as the DFT is
      return s;
    };
    const double at0 = xcorr(0);
    for (int lag = -T / 4; lag <= T / 4; ++lag)
      if (lag != 0) CHECK(xcorr(lag) < at0);
    ++checked;
  }
  CHECK(checked >= 8);
}

TEST_CASE("transfer: Eq. 8's phase system is solved exactly (matches gradient descent to convergence)") {
  const Animation walk = action("walk");
  auto m = motion_of(walk);
  PhaseGraph g(*walk.skeleton, m->dofs, 1.0, 1.0);
  REQUIRE(!g.edges().empty());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd e(g.edges().size());
  for (auto& v : e) v = u(rng);
  Eigen::VectorXd exact;
  g.solve(e, exact);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(g.dofs()), grad;
  for (int it = 0; it < 20000; ++it) {
    g.gradient(x, e, grad);
    x -= 0.01 * grad;
  }
  CHECK((x - exact).norm() < 1e-6);
  g.gradient(exact, e, grad);
  CHECK(grad.norm() < 1e-9);
  CHECK(g.objective(exact, e) <= g.objective(x, e) + 1e-12);
}

TEST_CASE("transfer: ground truth between actions (style given on walk only, stylize march)") {
  // Each style is a known per-DOF operator; the database has it on walk only. The
  // stylized march must come much closer to the operator applied to march than the
  // neutral march is, for each method.
  const Animation walk = action("walk", 6.0), march = action("march", 6.0, 30.0, 2);
  for (std::string style : {"proud", "tired", "angry"}) {
    for (Method method : {Method::core, Method::windowed, Method::generalized}) {
      CAPTURE(style);
      CAPTURE(to_string(method));
      TransferSettings st;
      st.method = method;
      st.window_seconds = {1.0, 1.2, 1.4};
      Engine e({lib(1, "walk", "neutral", walk), lib(2, "walk", style, styled(walk, style))}, style, st);
      const auto target = motion_of(march);
      const auto truth = motion_of(styled(march, style));
      const Motion out = e.run(*target);
      const double before = rms_diff(*target, *truth), after = rms_diff(out, *truth);
      MESSAGE(style << " " << to_string(method) << ": rms to truth " << before << " -> " << after);
      // Measured 2026-12-13: proud 0.35/0.24/0.32, tired 0.42/0.36/0.35, angry 0.30/0.21/0.20
      // (core/windowed/generalized). The remainder is the method's own: differences
      // are additive in amplitude, so an amplitude *scale* learned on walk's legs
      // under-shoots on march's larger swing.
      const double tol = test::tolerances()["ground_truth_ratio"][style][to_string(method)].get<double>();
      CHECK(after < tol * before);
    }
  }
}

TEST_CASE("settings JSON: window_selection and window_blend_width load, round-trip and are checked") {
  auto st = settings_from_json(nlohmann::json::parse(R"({"window_selection": "nearest", "window_blend_width": 0.75})"), "t.json");
  REQUIRE(st.ok());
  CHECK(st->window_selection == WindowSelection::nearest);
  CHECK(st->window_blend_width == 0.75);
  const nlohmann::json j = to_json(*st);
  CHECK(j["window_selection"] == "nearest");
  auto back = settings_from_json(j, "round trip");
  REQUIRE(back.ok());
  CHECK(back->window_selection == WindowSelection::nearest);
  CHECK(back->window_blend_width == 0.75);
  CHECK(TransferSettings{}.window_selection == WindowSelection::blend);  // the default chosen on dev
  for (const char* text : {R"({"window_selection": "nearst"})", R"({"window_blend_width": 0})", R"({"window_blend_width": "1"})"})
    CHECK(!settings_from_json(nlohmann::json::parse(text), "t.json").ok());
}

TEST_CASE("settings JSON: whole numbers out of range are refused, not wrapped into range (fuzz finding)") {
  // 4294967299 = 2^32 + 3 used to become k_neighbours = 3.
  for (const char* text : {R"({"k_neighbours": 4294967299})", R"({"up_axis": 4294967297})",
                           R"({"feet": {"blend_frames": 4294967297}})", R"({"feet": {"min_contact_frames": -4294967295}})",
                           R"({"k_neighbours": 18446744073709551615})", R"({"k_neighbours": 0})"}) {
    auto s = settings_from_json(nlohmann::json::parse(text), "t.json");
    REQUIRE_MESSAGE(!s.ok(), std::string(text));
    CHECK(s.error().message.find("must be a whole number from") != std::string::npos);
  }
  auto ok = settings_from_json(nlohmann::json::parse(R"({"k_neighbours": 64, "up_axis": 2, "feet": {"blend_frames": 1000}})"), "t.json");
  REQUIRE(ok.ok());
  CHECK(ok->k_neighbours == 64);
  CHECK(ok->motion.up_axis == 2);
  CHECK(ok->feet.up_axis == 2);
  CHECK(ok->feet.blend_frames == 1000);
}

TEST_CASE("settings JSON: the schema and settings_from_json give the same verdict on every fuzz seed and regression config") {
  // Drift between schemas/transfer-config.schema.json (python3-jsonschema) and the
  // C++ loader: lambda_s without a maximum in the schema, 3.0 as a whole number, a
  // non-string $schema and the removed lambda_ab_scale are regression files here.
  std::vector<fs::path> files;
  for (const char* dir : {STYLEFILL_SOURCE_DIR "/tests/fuzz/seeds/config", STYLEFILL_SOURCE_DIR "/tests/fuzz-regressions/config"})
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 10);
  test::TempDir tmp("schema-verdict");
  int accepted = 0;
  for (const fs::path& f : files) {
    CAPTURE(f.string());
    const fs::path log = tmp.path / "validate.log";
    const std::string cmd = "/usr/bin/python3 " + test::shell_quote(STYLEFILL_SOURCE_DIR "/scripts/validate-json.py") + " " +
                            test::shell_quote(STYLEFILL_SOURCE_DIR "/schemas/transfer-config.schema.json") + " " +
                            test::shell_quote(f.string()) + " > " + test::shell_quote(log.string()) + " 2>&1";
    const int rc = std::system(cmd.c_str());
    REQUIRE(WIFEXITED(rc));
    const bool schema_ok = WEXITSTATUS(rc) == 0;
    const auto cpp = settings_from_file(f.string());
    CHECK_MESSAGE(schema_ok == cpp.ok(), "schema: " << test::slurp(log) << "C++: " << (cpp.ok() ? "accepted" : cpp.error().to_string()));
    accepted += cpp.ok();
  }
  CHECK(accepted >= 3);  // both verdicts occur
  CHECK(accepted < static_cast<int>(files.size()));
}

TEST_CASE("style database: core builds no window caches, and windows too long or too large are refused up front") {
  const Animation walk = action("walk"), proud = styled(walk, "proud");
  TransferSettings st;
  spectral::FftPlans plans;
  auto core = StyleDb::build({lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", proud)}, "neutral", "proud", st, plans);
  REQUIRE_MESSAGE(core.ok(), core.error().to_string());
  CHECK((*core)->scales().empty());
  st.method = Method::windowed;
  st.window_seconds = paper_window_seconds();  // 17, 19, 21 frames at 120 fps
  auto windowed = StyleDb::build({lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", proud)}, "neutral", "proud", st, plans);
  REQUIRE_MESSAGE(windowed.ok(), windowed.error().to_string());
  CHECK((*windowed)->scales().size() == 1);  // all 5 frames at 30 fps: one scale of weight 1
  CHECK((*windowed)->scales().front().N == 5);
  CHECK((*windowed)->scales().front().weight == 1.0);
  // 10^4 s windows at 30 fps: 300,001 frames, a 150,001-bin spectrum per DOF and
  // neutral window, tens of GiB; 10^6 s: longer than kMaxWindowFrames.
  for (double seconds : {1e4, 1e6}) {
    st.window_seconds = {seconds};
    auto big = StyleDb::build({lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", proud)}, "neutral", "proud", st, plans);
    REQUIRE(!big.ok());
    CHECK(big.error().code == ErrorCode::validation);
    CHECK_MESSAGE(big.error().message.find(seconds < 1e5 ? "MiB" : "longer than") != std::string::npos, big.error().message);
  }
  // A window whose caches fit (one short neutral clip) but whose per-thread sliding sums
  // would not: refused by the scratch bound, naming it.
  const Animation short_walk = action("walk", 0.5), short_proud = styled(short_walk, "proud");
  st.window_seconds = {1e4};
  auto wide = StyleDb::build({lib(1, "walk", "neutral", short_walk), lib(2, "walk", "proud", short_proud)}, "neutral",
                             "proud", st, plans);
  REQUIRE(!wide.ok());
  CHECK(wide.error().code == ErrorCode::validation);
  CHECK_MESSAGE(wide.error().message.find("window scratch") != std::string::npos, wide.error().message);
}

TEST_CASE("transfer jobs validate: a database built for other settings, or a target of another shape, is refused by name") {
  const Animation walk = action("walk"), proud = styled(walk, "proud");
  const std::vector<LibraryClip> clips = {lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", proud)};
  spectral::FftPlans plans;
  const TransferSettings core_st;
  auto core = StyleDb::build(clips, "neutral", "proud", core_st, plans);
  REQUIRE(core.ok());
  const auto target = motion_of(action("wave", 3.3));
  plans.prepare(target->frame_count);
  auto refused = [&](const StyleDb& db, const TransferSettings& st, const char* says) {
    CAPTURE(says);
    Workspace ws(db, plans, st);
    const auto r = stylize(*target, db, st, plans, ws);
    REQUIRE(!r.ok());
    CHECK(r.error().code == ErrorCode::validation);
    CHECK_MESSAGE(r.error().message.find(says) != std::string::npos, r.error().message);
  };
  // A windowed transfer on a core database (no window index): it used to write zeros.
  TransferSettings win = core_st;
  win.method = Method::windowed;
  refused(**core, win, "was built with method core (no window index), but the transfer asks for windowed");
  win.method = Method::generalized;
  refused(**core, win, "asks for generalized");
  // Windows and pairing other than the database's.
  auto windowed = StyleDb::build(clips, "neutral", "proud", [] { TransferSettings s; s.method = Method::windowed; return s; }(), plans);
  REQUIRE(windowed.ok());
  TransferSettings other = (*windowed)->built_with();
  other.window_seconds = {1.0};
  refused(**windowed, other, "was built with windows of");
  other = (*windowed)->built_with();
  other.pairing = Pairing::nearest;
  refused(**windowed, other, "was built with pairing dtw");
  TransferSettings power = core_st;
  power.power.include_dc = true;
  refused(**core, power, "power include_dc");
  // k nearest windows under the window blend, which takes one window per pair: refused,
  // not silently ignored.
  other = (*windowed)->built_with();
  other.k_neighbours = 4;
  refused(**windowed, other, "k_neighbours is 4, but window_selection blend");
  other.window_selection = WindowSelection::nearest;
  {
    // Generalized with a minute-long window on an 80 s target: its per-frame spectra
    // (four doubles per frame, DOF and bin) would pass kMaxGeneralizedTargetBytes;
    // refused before anything is allocated.
    TransferSettings gen;
    gen.method = Method::generalized;
    gen.window_seconds = {60.0};
    auto gdb = StyleDb::build(clips, "neutral", "proud", gen, plans);
    REQUIRE_MESSAGE(gdb.ok(), gdb.error().to_string());
    const auto long_target = motion_of(action("wave", 80.0));
    plans.prepare(long_target->frame_count);
    Workspace wsg(**gdb, plans, gen);
    const auto r = stylize(*long_target, **gdb, gen, plans, wsg);
    REQUIRE(!r.ok());
    CHECK(r.error().code == ErrorCode::validation);
    CHECK_MESSAGE(r.error().message.find("of per-frame spectra, more than 2048 MiB") != std::string::npos, r.error().message);
  }
  {
    Workspace wsk(**windowed, plans, other);
    CHECK(stylize(*target, **windowed, other, plans, wsk).ok());
  }
  // The job itself: a target that shares no DOF with the database, an output of
  // another shape.
  const TransferSettings ok = (*windowed)->built_with();
  Workspace ws(**windowed, plans, ok);
  motion::Motion none = *target;
  for (auto& d : none.dofs) d.joint += 1000;  // keys no layout has
  motion::Motion out = none;
  const Status bad = WindowedTransferJob{&none, windowed->get(), &ok, &ws, &out, nullptr}.validate();
  REQUIRE(!bad.ok());
  CHECK(bad.error().message.find("share none with the style database for 'proud'") != std::string::npos);
  motion::Motion short_out = *target;
  short_out.frame_count -= 1;
  CHECK(!WindowedTransferJob{target.get(), windowed->get(), &ok, &ws, &short_out, nullptr}.validate().ok());
  motion::Motion good_out = *target;
  CHECK(WindowedTransferJob{target.get(), windowed->get(), &ok, &ws, &good_out, nullptr}.validate().ok());
}

TEST_CASE("style delta: blend weights follow the median distance, and the blend averages direction, keeps length") {
  const std::vector<double> d = {1.0, 2.0, 3.0};
  const auto w = blend_weights(d, 1.0);  // σ = median = 2
  CHECK(w[0] == doctest::Approx(std::exp(-1.0 / 8)));
  CHECK(w[1] == doctest::Approx(std::exp(-4.0 / 8)));
  CHECK(w[2] == doctest::Approx(std::exp(-9.0 / 8)));
  for (double x : blend_weights(std::vector<double>{0.0, 0.0}, 0.75)) CHECK(x == 1.0);  // σ = 0: all nearest
  // Median 0 (σ = 0): the limit σ → 0 keeps the pairs at the smallest distance only.
  CHECK(blend_weights(std::vector<double>{0.0, 5.0, 0.0}, 1.5) == std::vector<double>{1.0, 0.0, 1.0});
  // σ = 0.002: exp(−1/8e-6) underflows for every pair; scaled, the nearest keeps weight 1.
  const auto narrow = blend_weights(d, 1e-3);
  CHECK(narrow[0] == 1.0);
  CHECK(narrow[1] == 0.0);
  // Two pairs whose posture changes are perpendicular, of lengths 3 and 1, equal
  // weights: the blend points along the mean unit direction (1, 1)/√2 and has the mean
  // length 2, where a plain mean would have length √10/2 ≈ 1.58.
  StyleDelta a, b;
  for (StyleDelta* x : {&a, &b}) {
    x->bins = 2;
    x->present = {1, 1, 0};
    x->dR.assign(6, 0.0);
    x->dmu.assign(3, 0.0);
    x->ratio.assign(3, 1.0);
  }
  a.dmu = {3.0, 0.0, 0.0};
  b.dmu = {0.0, 1.0, 0.0};
  a.dR[1] = 2.0;
  b.dR[1] = 4.0;
  a.ratio[0] = 4.0;
  b.ratio[0] = 1.0;
  const std::vector<StyleDelta> both = {a, b};
  const std::vector<double> eq = {1.0, 1.0};
  const StyleDelta m = blend_deltas(both, eq);
  CHECK(m.dmu[0] == doctest::Approx(std::sqrt(2.0)));
  CHECK(m.dmu[1] == doctest::Approx(std::sqrt(2.0)));
  CHECK(m.dmu[2] == 0.0);
  CHECK(!m.present[2]);
  CHECK(m.dR[1] == doctest::Approx(3.0));      // weighted mean of ΔR
  CHECK(m.ratio[0] == doctest::Approx(2.0));   // geometric mean of 4 and 1
  // One pair alone is returned as it is.
  const StyleDelta one = blend_deltas(std::vector<StyleDelta>{a}, std::vector<double>{0.3});
  CHECK(one.dmu == a.dmu);
  CHECK(one.ratio[0] == doctest::Approx(4.0));
}

namespace {

// Two actions with two neutral and two styled takes each: 8 pairs over 8 clips, of
// different lengths, and their spectra on a target's DOFs.
struct BlendFixture {
  spectral::FftPlans plans;
  std::shared_ptr<const Motion> target = motion_of(action("march", 4.2));
  std::vector<ClipSpectrum> spectra;
  std::vector<const ClipSpectrum*> ptrs;
  std::vector<std::array<int, 2>> pairs;  // (styled, neutral)
  BlendFixture() {
    std::vector<std::shared_ptr<const Motion>> motions;
    for (const char* name : {"walk", "wave"})
      for (int take : {1, 2}) {
        motions.push_back(motion_of(action(name, 3.0 + take, 30.0, take)));
        motions.push_back(motion_of(styled(action(name, 3.5 + take, 30.0, take + 2), "tired")));
      }
    for (const auto& m : motions) plans.prepare(m->frame_count);
    plans.prepare(target->frame_count);
    spectral::FftScratch scratch(plans.max_length());
    for (const auto& m : motions) spectra.push_back(clip_spectrum(*m, target->dofs, plans, scratch));
    for (const auto& cs : spectra) ptrs.push_back(&cs);
    // Clips 0..3 are walk (neutral 0, 2; styled 1, 3), 4..7 wave (neutral 4, 6; styled 5, 7).
    for (int base : {0, 4})
      for (int n : {base, base + 2})
        for (int st : {base + 1, base + 3}) pairs.push_back({st, n});
  }
};

}  // namespace

TEST_CASE("style delta: blend_pairs, one resampling per clip, equals the pairwise blend of pair_delta") {
  BlendFixture fx;
  auto& [plans, target, spectra, ptrs, pairs] = fx;
  std::vector<double> w;
  for (std::size_t i = 0; i < pairs.size(); ++i) w.push_back(0.2 + 0.1 * static_cast<double>(i % 7));
  std::vector<StyleDelta> each;
  for (const auto& [st, n] : pairs) each.push_back(pair_delta(spectra[st], spectra[n], *target, 0.5));
  const StyleDelta slow = blend_deltas(each, w);
  const StyleDelta fast = blend_pairs(ptrs, pairs, w, *target, 0.5);
  REQUIRE(fast.bins == slow.bins);
  CHECK(fast.present == slow.present);
  CHECK(fast.dmu == slow.dmu);      // the same code path
  CHECK(fast.ratio == slow.ratio);
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < slow.dR.size(); ++i) {
    worst = std::max(worst, std::abs(fast.dR[i] - slow.dR[i]));
    scale = std::max(scale, std::abs(slow.dR[i]));
  }
  CHECK(scale > 1e-3);  // the test has something to compare
  CHECK(worst <= 1e-12 * scale);
  // Each pair's posture and ratio given (what a style database makes once per style):
  // the same bits as computing them here, and ΔR is still the clips'.
  std::vector<StyleDelta> posture;
  for (const auto& [st, n] : pairs)
    posture.push_back(pair_delta(spectra[st], dof_powers(spectra[st]), spectra[n], dof_powers(spectra[n]), *target, 0.5, false));
  const StyleDelta given = blend_pairs(ptrs, pairs, w, *target, 0.5, posture);
  CHECK(given.present == fast.present);
  CHECK(given.dmu == fast.dmu);
  CHECK(given.ratio == fast.ratio);
  CHECK(given.dR == fast.dR);
  // A wrong posture shows: the given one is what is read.
  posture.front().dmu.assign(posture.front().dmu.size(), 1.0);
  CHECK(blend_pairs(ptrs, pairs, w, *target, 0.5, posture).dmu != fast.dmu);
}

TEST_CASE("grouped blend: the pairs summed per neutral clip give blend_pairs' blend, and the groups' weights its bits") {
  BlendFixture fx;
  auto& [plans, target, spectra, ptrs, pairs] = fx;
  // Holes: walk's first styled clip lacks DOF 3 and wave's first neutral clip DOF 5, so
  // some pairs of a group have a DOF and others not (the ΔR coefficients follow presence).
  for (const auto& [c, d] : {std::pair<int, int>{1, 3}, {4, 5}}) {
    ClipSpectrum& cs = spectra[c];
    cs.present[d] = 0;
    cs.mean[d] = 0;
    std::fill(cs.R.begin() + static_cast<std::ptrdiff_t>(d) * cs.bins, cs.R.begin() + static_cast<std::ptrdiff_t>(d + 1) * cs.bins, 0.0);
  }
  const std::vector<StyleDelta> posture = pair_postures(ptrs, pairs, *target, 0.5);
  REQUIRE_FALSE(posture[0].present[3]);  // pair (1, 0)
  REQUIRE(posture[1].present[3]);        // pair (3, 0)
  // Distances per neutral clip (4 groups of 2 pairs), as a database's blend has them.
  const std::vector<double> clip_distance{0.7, 0, 1.3, 0, 0.9, 0, 2.1, 0};
  {
    const PairGroups groups = group_pairs(ptrs, pairs, posture);
    REQUIRE(groups.neutral == std::vector<int>{0, 2, 4, 6});
    CHECK(groups.pairs_in == std::vector<int>{2, 2, 2, 2});
    CHECK(groups.sets.size() == 2);  // walk's styled clips share one set, wave's the other
    // The groups' weights have the bits of blend_weights over the pairs' distances.
    std::vector<double> distance, pair_distance;
    for (int n : groups.neutral) distance.push_back(clip_distance[n]);
    for (const auto& [s, n] : pairs) pair_distance.push_back(clip_distance[n]);
    std::vector<double> gw(distance.size());
    group_weights(distance, groups.pairs_in, 1.5, gw);
    const std::vector<double> w = blend_weights(pair_distance, 1.5);
    for (std::size_t p = 0; p < pairs.size(); ++p) CHECK(w[p] == gw[groups.group_of_pair[p]]);
    const StyleDelta grouped = blend_groups(ptrs, groups, gw, *target);
    const StyleDelta pairwise = blend_pairs(ptrs, pairs, w, *target, 0.5, posture);
    REQUIRE(grouped.bins == pairwise.bins);
    CHECK(grouped.present == pairwise.present);
    double worst = 0, scale = 0;
    auto compare = [&](const std::vector<double>& a, const std::vector<double>& b) {
      REQUIRE(a.size() == b.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        worst = std::max(worst, std::abs(a[i] - b[i]));
        scale = std::max(scale, std::abs(b[i]));
      }
    };
    compare(grouped.dR, pairwise.dR);
    compare(grouped.dmu, pairwise.dmu);
    compare(grouped.ratio, pairwise.ratio);
    CHECK(scale > 1e-3);  // something to compare
    CHECK(worst <= 1e-12 * scale);
    // Read twice, the styled sums per target length are made once and give the same bits.
    CHECK(blend_groups(ptrs, groups, gw, *target).dR == grouped.dR);
    CHECK(groups.styled_sums.at(ptrs, groups, target->frame_count) ==
          groups.styled_sums.at(ptrs, groups, target->frame_count));
    // Each clip's share is the sum of its pairs' shares (a pair's counts for both clips).
    std::vector<double> share(ptrs.size(), 0.0), of_pairs(ptrs.size(), 0.0);
    group_shares(groups, gw, share);
    double wsum = 0;
    for (double x : w) wsum += x;
    for (std::size_t p = 0; p < pairs.size(); ++p)
      for (int c : pairs[p]) of_pairs[c] += w[p] / wsum;
    double styled_total = 0;
    for (std::size_t c = 0; c < ptrs.size(); ++c) {
      CHECK(share[c] == doctest::Approx(of_pairs[c]).epsilon(1e-14));
      if (c % 2 == 1) styled_total += share[c];
    }
    CHECK(styled_total == doctest::Approx(1.0).epsilon(1e-14));
    // Without ratios (Eq. 5 reads none) the posture is the same bits and every ratio 1.
    const PairGroups plain = group_pairs(ptrs, pairs, posture, false);
    CHECK(plain.log_ratio.empty());
    const StyleDelta unscaled = blend_groups(ptrs, plain, gw, *target);
    CHECK(unscaled.dmu == grouped.dmu);
    CHECK(unscaled.dR == grouped.dR);
    CHECK(std::all_of(unscaled.ratio.begin(), unscaled.ratio.end(), [](double r) { return r == 1.0; }));
    CHECK(std::any_of(grouped.ratio.begin(), grouped.ratio.end(), [](double r) { return r != 1.0; }));
    // A group's sums are what is read: change one and the blend changes.
    PairGroups wrong = groups;
    wrong.dir[3] += 1.0;
    CHECK(blend_groups(ptrs, wrong, gw, *target).dmu != grouped.dmu);
  }
  {
    // Clips of one length are summed before they are resampled: walk's second styled
    // take made as long as its first (the neutral clips 0 and 4 share a length already).
    spectral::FftScratch scratch(plans.max_length());
    const auto same_length = motion_of(styled(action("walk", 4.5, 30.0, 3), "tired"));
    REQUIRE(same_length->frame_count == spectra[1].n);
    spectra[3] = clip_spectrum(*same_length, target->dofs, plans, scratch);
    REQUIRE(spectra[0].n == spectra[4].n);
    const std::vector<StyleDelta> post = pair_postures(ptrs, pairs, *target, 0.5);
    const PairGroups groups = group_pairs(ptrs, pairs, post);
    CHECK(groups.length_starts.size() == 3);  // 2 neutral lengths: 0 with 4, 2 with 6
    CHECK(groups.set_styled[0] == std::vector<int>{1, 3});
    const std::vector<double> gw{0.9, 0.4, 0.7, 0.2};
    std::vector<double> w;
    for (std::size_t p = 0; p < pairs.size(); ++p) w.push_back(gw[groups.group_of_pair[p]]);
    const StyleDelta grouped = blend_groups(ptrs, groups, gw, *target);
    const StyleDelta pairwise = blend_pairs(ptrs, pairs, w, *target, 0.5, post);
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < pairwise.dR.size(); ++i) {
      worst = std::max(worst, std::abs(grouped.dR[i] - pairwise.dR[i]));
      scale = std::max(scale, std::abs(pairwise.dR[i]));
    }
    CHECK(scale > 1e-3);
    CHECK(worst <= 1e-12 * scale);
  }
  // Most pair distances 0 (σ = 0): only the nearest get a weight, as blend_weights; an
  // even count with a median between two groups; a kernel so narrow every weight underflows.
  for (const auto& [distance, times] : {std::pair<std::vector<double>, std::vector<int>>{{0, 0, 0, 2}, {2, 2, 2, 2}},
                                        {{0, 0, 1, 2}, {1, 1, 3, 1}},
                                        {{40, 1e3, 39, 77}, {1, 2, 1, 3}}}) {
    std::vector<double> expanded;
    for (std::size_t k = 0; k < distance.size(); ++k) expanded.insert(expanded.end(), times[k], distance[k]);
    for (double width : {1.5, 1e-3}) {
      std::vector<double> gw(distance.size());
      group_weights(distance, times, width, gw);
      const std::vector<double> pw = blend_weights(expanded, width);
      for (std::size_t k = 0, p = 0; k < distance.size(); p += times[k++]) CHECK(gw[k] == pw[p]);
    }
  }
  std::vector<double> gw(4);
  group_weights(std::vector<double>{0, 0, 0, 2}, std::vector<int>{2, 2, 2, 2}, 1.5, gw);
  CHECK(gw == std::vector<double>{1, 1, 1, 0});
}

TEST_CASE("settings: the segmented settings round-trip through JSON") {
  TransferSettings seg;
  seg.method = Method::segmented;
  seg.segment_crossfade_seconds = 0.3;
  seg.segments.threshold = 0.2;
  seg.segments.min_seconds = 0.75;
  seg.segments.max_segments = 5;
  seg.segments.use_speed = false;
  seg.segments.fixed_seconds = 1.5;
  seg.segments.speed_seconds = 0.4;
  const auto seg_back = settings_from_json(to_json(seg), "t");
  REQUIRE(seg_back.ok());
  CHECK(to_json(*seg_back) == to_json(seg));
  CHECK(seg_back->segment_crossfade_seconds == 0.3);
  CHECK(seg_back->segments.max_segments == 5);
}

TEST_CASE("style delta: the amplitude ratio of a pair is the styled/neutral motion amplitude, and core applies it") {
  // Styled = neutral with every rotation DOF's motion around its mean doubled: the ratio
  // is 2 on moving DOFs; with Eq. 5's ΔR the AC change is then R + s·ΔR, scaled by 2.
  const Animation walk = action("walk");
  const auto n = motion_of(walk);
  Motion big = *n;
  for (int d = 0; d < big.dof_count(); ++d) {
    auto v = big.dof(d);
    double mean = 0;
    for (double x : v) mean += x / v.size();
    for (double& x : v) x = mean + 2.0 * (x - mean);
  }
  spectral::FftPlans plans;
  plans.prepare(n->frame_count);
  spectral::FftScratch scratch(plans.max_length());
  const ClipSpectrum sn = clip_spectrum(*n, n->dofs, plans, scratch), sb = clip_spectrum(big, n->dofs, plans, scratch);
  const StyleDelta delta = pair_delta(sb, sn, *n);
  int moving = 0;
  for (int d = 0; d < n->dof_count(); ++d) {
    if (spectral::drms_power(sn.amplitudes(d), sn.n) < 1e-6) continue;
    ++moving;
    CHECK(delta.ratio[d] == doctest::Approx(2.0).epsilon(1e-9));
    CHECK(delta.dmu[d] == doctest::Approx(0.0).scale(1.0));
  }
  CHECK(moving > 10);
  // With a prior, every ratio is pulled toward 1, the more the less the DOF moves.
  const StyleDelta pulled = pair_delta(sb, sn, *n, 0.5);
  int a = -1, b = -1;  // the least and the most moving DOF
  for (int d = 0; d < n->dof_count(); ++d) {
    const double p = spectral::drms_power(sn.amplitudes(d), sn.n);
    if (p < 1e-6) continue;
    CHECK(pulled.ratio[d] > 1.0);
    CHECK(pulled.ratio[d] < 2.0);
    if (a < 0 || p < spectral::drms_power(sn.amplitudes(a), sn.n)) a = d;
    if (b < 0 || p > spectral::drms_power(sn.amplitudes(b), sn.n)) b = d;
  }
  CHECK(pulled.ratio[a] < pulled.ratio[b]);
  // A target equal to the neutral clip: Eq. 5 gives R(1 + R/max R) on AC, the ratio
  // doubles that; turning the ratio off must give a different, smaller motion.
  TransferSettings on, off, ratio;
  on.ac = AcPolicy::eq5_then_ratio;
  off.ac = AcPolicy::eq5;
  ratio.ac = AcPolicy::ratio;
  Motion out_on = *n, out_off = *n, out_ratio = *n;
  CoreTransferJob{n.get(), &delta, &on, &plans, &scratch, &out_on}.run();
  CoreTransferJob{n.get(), &delta, &off, &plans, &scratch, &out_off}.run();
  CoreTransferJob{n.get(), &delta, &ratio, &plans, &scratch, &out_ratio}.run();
  CHECK(rms_diff(out_on, *n) > 1.5 * rms_diff(out_off, *n));
  // The ratio alone (without a prior) reproduces the operator exactly: the styled clip.
  CHECK(rms_diff(out_ratio, big) < 1e-9);

  // validate() names what a job lacks before run() reads past it.
  auto refused = [](const CoreTransferJob& job, const char* says) {
    const Status st = job.validate();
    REQUIRE(!st.ok());
    CHECK_MESSAGE(st.error().message.find(says) != std::string::npos, st.error().message);
  };
  CHECK(CoreTransferJob{n.get(), &delta, &on, &plans, &scratch, &out_on}.validate().ok());
  refused(CoreTransferJob{n.get(), nullptr, &on, &plans, &scratch, &out_on}, "a pointer is not set");
  StyleDelta shorter = delta;
  shorter.dmu.pop_back();
  refused(CoreTransferJob{n.get(), &shorter, &on, &plans, &scratch, &out_on}, "not on the target's");
  StyleDelta no_ratio = delta;
  no_ratio.ratio.clear();
  CHECK(CoreTransferJob{n.get(), &no_ratio, &off, &plans, &scratch, &out_off}.validate().ok());  // eq5 reads none
  refused(CoreTransferJob{n.get(), &no_ratio, &ratio, &plans, &scratch, &out_ratio}, "not on the target's");
  Motion one_frame_less = *n;
  one_frame_less.frame_count -= 1;
  refused(CoreTransferJob{n.get(), &delta, &on, &plans, &scratch, &one_frame_less}, "output is not shaped");
  spectral::FftPlans unprepared;
  refused(CoreTransferJob{n.get(), &delta, &on, &unprepared, &scratch, &out_on}, "no FFT plan");
  spectral::FftScratch small(8);
  refused(CoreTransferJob{n.get(), &delta, &on, &plans, &small, &out_on}, "FFT scratch holds 8");
}
