// Temporal coherence of the windowed and generalized transfer (delta_smoothing_seconds):
// on a database built to tempt it, two actions whose styles change the posture in
// opposite directions, the per-frame nearest window keeps switching and the change a
// frame gets jumps; smoothed over time it does not. Identity still holds. Then the window
// blend (window_selection: every pair's nearest window, kernel-weighted).
#include <doctest/doctest.h>

#include <cmath>

#include "transfer_support.hpp"

namespace {

// `a` with `degrees` added to every frame of one rotation channel of `joint`.
Animation offset(Animation a, const std::string& joint, double degrees) {
  const int j = a.skeleton->find(joint);
  REQUIRE(j >= 0);
  const int c = a.skeleton->channel_begin(j) + static_cast<int>(a.skeleton->channels(j).size()) - 2;  // the middle axis
  for (double& v : a.channel(c)) v += degrees;
  return a;
}

// The largest, over DOFs, mean absolute frame-to-frame change of (output − target).
double jumpiness(const Motion& out, const Motion& target) {
  double worst = 0;
  for (int d = 0; d < target.dof_count(); ++d) {
    double s = 0;
    for (int t = 1; t < target.frame_count; ++t)
      s += std::abs((out.dof(d)[t] - target.dof(d)[t]) - (out.dof(d)[t - 1] - target.dof(d)[t - 1]));
    worst = std::max(worst, s / (target.frame_count - 1));
  }
  return worst;
}

// `a` with every channel of `joint` and its descendants delayed by `frames` (circularly):
// the same magnitudes, other phases between that limb and the rest of the body.
Animation delayed(Animation a, const std::string& joint, int frames) {
  const int j0 = a.skeleton->find(joint);
  REQUIRE(j0 >= 0);
  const int T = a.frame_count;
  for (int j = j0; j < a.skeleton->joint_count(); ++j) {
    int p = j;
    while (p > j0) p = a.skeleton->parent(p);
    if (p != j0) continue;
    for (int c = a.skeleton->channel_begin(j); c < a.skeleton->channel_begin(j) + static_cast<int>(a.skeleton->channels(j).size()); ++c) {
      const std::vector<double> v(a.channel(c).begin(), a.channel(c).end());
      for (int t = 0; t < T; ++t) a.channel(c)[t] = v[static_cast<std::size_t>(((t - frames) % T + T) % T)];
    }
  }
  return a;
}

// Blocks of `block` frames taken in turn from a and b (same skeleton, a's length):
// its windows are near one action's, then the other's.
Animation spliced(const Animation& a, const Animation& b, int block) {
  Animation out = a;
  for (int c = 0; c < a.skeleton->channel_count(); ++c)
    for (int t = 0; t < std::min(a.frame_count, b.frame_count); ++t)
      if ((t / block) % 2 == 1) out.channel(c)[t] = b.channel(c)[t];
  return out;
}

// Settings of a windowed method with one window of `seconds` and no foot cleanup.
TransferSettings window_settings(Method m, double seconds) {
  TransferSettings st;
  st.method = m;
  st.window_seconds = {seconds};
  st.foot_cleanup = false;
  return st;
}

}  // namespace

TEST_CASE("windowed: smoothing the style difference over time stops the per-frame jumps of a tempting database") {
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  // "lean": walk leans one way, squat the other; the target switches between a walk and
  // a squat every 10 frames, so its nearest window keeps changing sides.
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "lean", offset(walk, "Spine", 25)),
                                 lib(3, "squat", "neutral", squat), lib(4, "squat", "lean", offset(squat, "Spine", -25))};
  const auto target = motion_of(spliced(action("walk", 3.5, 30.0, 2), action("squat", 3.5, 30.0, 2), 10));
  for (Method m : {Method::windowed, Method::generalized}) {
    CAPTURE(to_string(m));
    TransferSettings st;
    st.method = m;
    st.window_seconds = {0.2};
    st.foot_cleanup = false;
    st.delta_smoothing_seconds = 0;  // the paper: per frame
    st.window_selection = WindowSelection::nearest;  // the paper's pick, which switches
    Engine raw(clips, "lean", st);
    const double jumpy = jumpiness(raw.run(*target), *target);
    st.delta_smoothing_seconds = 0.5;
    Engine smooth(clips, "lean", st);
    const Motion out = smooth.run(*target);
    const double calm = jumpiness(out, *target);
    MESSAGE(to_string(m) << ": frame-to-frame change of the style change " << jumpy << " per frame unsmoothed, " << calm
                         << " smoothed");
    CHECK(jumpy > 0.5);          // the database tempts it: the change jumps
    CHECK(calm < 0.25 * jumpy);  // smoothed, it moves slowly
    // The style still arrives: the smoothed output differs from the target.
    double moved = 0;
    for (std::size_t i = 0; i < out.values.size(); ++i) moved = std::max(moved, std::abs(out.values[i] - target->values[i]));
    CHECK(moved > 1.0);
  }
}

TEST_CASE("windowed: with smoothing, a source equal to its reference still gives the input back") {
  const Animation walk = action("walk"), wave = action("wave", 3.3);
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "copy", walk),
                                 lib(3, "wave", "neutral", wave), lib(4, "wave", "copy", wave)};
  const auto target = motion_of(action("squat", 3.7));
  for (Method m : {Method::windowed, Method::generalized})
    for (WindowSelection sel : {WindowSelection::blend, WindowSelection::nearest}) {
      CAPTURE(to_string(m));
      CAPTURE(to_string(sel));
      TransferSettings st = window_settings(m, 0.5);
      st.delta_smoothing_seconds = 0.5;
      st.window_selection = sel;
      Engine e(clips, "copy", st);
      const Motion out = e.run(*target);
      double worst = 0;
      for (std::size_t i = 0; i < out.values.size(); ++i) worst = std::max(worst, std::abs(out.values[i] - target->values[i]));
      CHECK(worst < 1e-6);
    }
}

TEST_CASE("generalized: the phase targets of Eq. 8 are smoothed over time too") {
  // A style that only shifts a limb's timing (its phase against the body), one way in
  // the walk and the other way in the squat: magnitudes hardly change, so what jumps
  // frame to frame unsmoothed is the phase change taken from the nearest window.
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "late", delayed(walk, "LeftShoulder", 4)),
                                 lib(3, "squat", "neutral", squat),
                                 lib(4, "squat", "late", delayed(squat, "LeftShoulder", -4))};
  const auto target = motion_of(spliced(action("walk", 3.5, 30.0, 2), action("squat", 3.5, 30.0, 2), 10));
  TransferSettings st;
  st.method = Method::generalized;
  st.window_seconds = {0.5};
  st.foot_cleanup = false;
  st.delta_smoothing_seconds = 0;
  st.window_selection = WindowSelection::nearest;  // the paper's pick, which switches
  Engine raw(clips, "late", st);
  const double jumpy = jumpiness(raw.run(*target), *target);
  st.delta_smoothing_seconds = 0.5;
  Engine smooth(clips, "late", st);
  const double calm = jumpiness(smooth.run(*target), *target);
  MESSAGE("generalized, phase-only style: frame-to-frame change of the style change " << jumpy << " unsmoothed, " << calm
                                                                                     << " smoothed");
  CHECK(jumpy > 0.5);
  CHECK(calm < 0.2 * jumpy);  // measured: 0.09 of it; with the magnitudes smoothed but not the phases, 0.30
}

TEST_CASE("generalized: Eq. 8's phase targets average over the neighbours the magnitudes blend") {
  // Two pairs on one neutral walk (two actions of the same clips, so every target window
  // is equally near both, a tie): one style delays a limb, the other either delays it too
  // or copies the walk. Blended (window_selection blend), each edge target is the weighted
  // mean of the pairs' phasors, so one delaying pair of two gives about half the phase
  // change (what generalized adds to windowed's magnitudes) of two; taken from the
  // nearest window alone, the tie would give all of it or none.
  const Animation walk = action("walk");
  const auto target = motion_of(action("walk", 3.5, 30.0, 2));
  auto phase_change = [&](bool both_delay) {
    const Animation late = delayed(walk, "LeftShoulder", 2);
    std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "late", late),
                                   lib(3, "stroll", "neutral", walk), lib(4, "stroll", "late", both_delay ? late : walk)};
    Motion out[2];
    for (Method m : {Method::windowed, Method::generalized}) {
      TransferSettings st = window_settings(m, 2.0);
      st.delta_smoothing_seconds = 0;
      st.lambda_s = 0;  // no smoothing of the magnitudes' change, which windowed lacks
      Engine e(clips, "late", st);
      out[m == Method::generalized] = e.run(*target);
    }
    double s2 = 0;
    for (std::size_t i = 0; i < out[0].values.size(); ++i) s2 += std::pow(out[1].values[i] - out[0].values[i], 2);
    return std::sqrt(s2 / static_cast<double>(out[0].values.size()));
  };
  const double both = phase_change(true), one = phase_change(false);
  MESSAGE("generalized, blended phase targets: RMS phase change " << both << " with two delaying pairs, " << one
                                                                  << " with one");
  CHECK(both > 0.3);  // measured 0.47; one delaying pair 0.49 of it
  CHECK(one > 0.3 * both);
  CHECK(one < 0.7 * both);
}

TEST_CASE("generalized: with phase_term paper, the source's own neutral clip keeps its phases") {
  // The paper's binary term pulls relative phases to the source's, (A^s_i − A^s_j),
  // against the target's own: with the source a copy of its reference and the target
  // that reference, each frame's nearest window is its own (distance 0), the pull is 0
  // and the clip comes back. A wrong sign of the target's rotation would double it.
  // The walk's swing grows over the clip, so no two windows have the same power (a
  // periodic clip's windows a half cycle apart would, with other phases).
  Animation walk = action("walk");
  for (int c = 0; c < walk.skeleton->channel_count(); ++c)
    for (int t = 0; t < walk.frame_count; ++t) walk.channel(c)[t] *= 0.5 + static_cast<double>(t) / walk.frame_count;
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "copy", walk)};
  const auto target = motion_of(walk);
  for (double sigma : {0.0, 0.5}) {
    CAPTURE(sigma);
    TransferSettings st = window_settings(Method::generalized, 2.0);
    st.phase_term = PhaseTerm::paper;
    st.delta_smoothing_seconds = sigma;
    Engine e(clips, "copy", st);
    const Motion out = e.run(*target);
    double worst = 0;
    for (std::size_t i = 0; i < out.values.size(); ++i) worst = std::max(worst, std::abs(out.values[i] - target->values[i]));
    MESSAGE("phase_term paper, identity: largest change " << worst);
    CHECK(worst < 1e-4);
  }
}

namespace window_blend_test {

// The size of the mean change (output − target) over the DOFs of `joint`'s rotation.
double posture_change(const Motion& out, const Motion& target, const std::string& joint) {
  const int j = target.skeleton->find(joint);
  REQUIRE(j >= 0);
  double s2 = 0;
  for (int d = 0; d < target.dof_count(); ++d) {
    const stylefill::motion::DofKind k = target.dofs[d].kind;
    if (target.dofs[d].joint != j || (k != stylefill::motion::DofKind::rotation && k != stylefill::motion::DofKind::rotation_log))
      continue;
    double m = 0;
    for (int t = 0; t < target.frame_count; ++t) m += out.dof(d)[t] - target.dof(d)[t];
    m /= target.frame_count;
    s2 += m * m;
  }
  return std::sqrt(s2);
}

}  // namespace window_blend_test

TEST_CASE("windowed: nearest_per_pair gives every pair's nearest window, nearest first, the first as nearest()'s") {
  const Animation walk = action("walk"), squat = action("squat", 3.7), wave = action("wave", 3.3);
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk),   lib(2, "walk", "s", offset(walk, "Spine", 10)),
                                 lib(3, "squat", "neutral", squat), lib(4, "squat", "s", offset(squat, "Spine", 20)),
                                 lib(5, "wave", "neutral", wave),   lib(6, "wave", "s", offset(wave, "Spine", 30))};
  Engine e(clips, "s", window_settings(Method::windowed, 0.3));
  const ScaleIndex& sc = e.db->scales().front();
  Eigen::MatrixXd q(3, sc.features.cols());
  q.row(0) = sc.features.row(5);
  q.row(1) = sc.features.row(static_cast<Eigen::Index>(sc.features.rows()) - 3) * 1.1;
  q.row(2).setConstant(0.37);
  std::vector<Neighbour> per_pair, one;
  e.db->nearest_per_pair(0, q, per_pair);
  e.db->nearest(0, q, 1, one);
  const int P = static_cast<int>(e.db->pairs().size());
  REQUIRE(P == 3);
  REQUIRE(per_pair.size() == static_cast<std::size_t>(3 * P));
  for (int r = 0; r < 3; ++r) {
    CAPTURE(r);
    CHECK(per_pair[r * P].window == one[r].window);
    std::vector<int> seen;
    for (int i = 0; i < P; ++i) {
      const Neighbour& nb = per_pair[r * P + i];
      const int pair = sc.owner[nb.window].first;
      seen.push_back(pair);
      if (i > 0) CHECK(per_pair[r * P + i - 1].distance2 <= nb.distance2);
      // No window of this pair is nearer.
      for (Eigen::Index w = 0; w < sc.features.rows(); ++w)
        if (sc.owner[w].first == pair) CHECK((sc.features.row(w) - q.row(r)).squaredNorm() >= nb.distance2 - 1e-9);
    }
    std::sort(seen.begin(), seen.end());
    CHECK(seen == std::vector<int>{0, 1, 2});
  }
}

TEST_CASE("windowed: window_selection blend averages the pairs' posture changes by direction, and a narrow kernel is nearest") {
  // Two actions whose styles change different joints: walk bends the spine by 10°, squat
  // the left shoulder by 30°. With weights alike (a very wide kernel) the direction-averaged
  // change gives both joints the same size (a plain mean would give the spine a third of
  // the shoulder's); nearest (k = 1) gives one joint all and the other nothing.
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "s", offset(walk, "Spine", 10)),
                                 lib(3, "squat", "neutral", squat),
                                 lib(4, "squat", "s", offset(squat, "LeftShoulder", 30))};
  const auto target = motion_of(action("wave", 3.5));
  for (Method m : {Method::windowed, Method::generalized}) {
    CAPTURE(to_string(m));
    TransferSettings st = window_settings(m, 0.5);
    st.window_selection = WindowSelection::blend;
    st.window_blend_width = 1000;
    Engine wide(clips, "s", st);
    const Motion out = wide.run(*target);
    const double spine = window_blend_test::posture_change(out, *target, "Spine");
    const double shoulder = window_blend_test::posture_change(out, *target, "LeftShoulder");
    MESSAGE(to_string(m) << ", wide kernel: spine " << spine << ", shoulder " << shoulder);
    // Equal weights: direction (e_spine + e_shoulder)/2, length (10 + 30)/2 = 20, so each
    // joint gets 20/√2 (measured 14.1429); the plain mean would give 5 and 15.
    CHECK(spine == doctest::Approx(20 / std::sqrt(2.0)).epsilon(0.02));
    CHECK(shoulder == doctest::Approx(20 / std::sqrt(2.0)).epsilon(0.02));
    // Narrow: only each frame's nearest pair counts, as nearest with k = 1.
    st.window_blend_width = 1e-3;
    Engine narrow(clips, "s", st);
    st.window_selection = WindowSelection::nearest;
    st.k_neighbours = 1;
    Engine nearest(clips, "s", st);
    const Motion a = narrow.run(*target), b = nearest.run(*target);
    double worst = 0;
    for (std::size_t i = 0; i < a.values.size(); ++i) worst = std::max(worst, std::abs(a.values[i] - b.values[i]));
    CHECK(worst < 1e-6);
    const double nspine = window_blend_test::posture_change(b, *target, "Spine");
    const double nshoulder = window_blend_test::posture_change(b, *target, "LeftShoulder");
    MESSAGE(to_string(m) << ", nearest: spine " << nspine << ", shoulder " << nshoulder);
    CHECK(std::abs(nspine - nshoulder) > 0.5 * std::max(nspine, nshoulder));  // measured: 0 and 30
  }
}

TEST_CASE("windowed: a window's analysis has the same bits whichever frames came before it") {
  // 25 s at 30 fps: 750 frames, past the restarts at 256 and 512 (and at 301 and 602).
  const auto mp = motion_of(action("walk", 25.0, 30.0, 4));
  const Motion& m = *mp;
  const auto& layout = m.dofs;
  const DofSignals sig = dof_signals(m, layout);
  const int D = static_cast<int>(layout.size());
  for (int N : {5, 61, 301}) {
    CAPTURE(N);
    WindowScratch in_order(N, D), jumping(N, D);
    in_order.bind(sig);
    jumping.bind(sig);
    std::vector<std::vector<double>> R(m.frame_count), C(m.frame_count), mu(m.frame_count);
    for (int t = 0; t < m.frame_count; ++t) {
      analyze_window(in_order, t, {.centre = true});
      R[t] = in_order.R, C[t] = in_order.centre, mu[t] = in_order.mean;
    }
    // Backwards, and in strides that cross the restarts.
    int differ = 0;
    for (int t = m.frame_count - 1; t >= 0; t -= 7) {
      analyze_window(jumping, t, {.centre = true});
      differ += jumping.R != R[t] || jumping.centre != C[t] || jumping.mean != mu[t];
    }
    // Forwards in strides: slides on from the last window within a period, restarts past it.
    for (int t = 3; t < m.frame_count; t += 37) {
      analyze_window(jumping, t, {.centre = true});
      differ += jumping.R != R[t] || jumping.centre != C[t] || jumping.mean != mu[t];
    }
    CHECK(differ == 0);
    // The centre shares sum to the centre sample minus mu: the signal itself.
    for (int t : {0, 17, m.frame_count - 1}) {
      analyze_window(in_order, t, {.centre = true});
      for (int d = 0; d < D; ++d) {
        double v = in_order.mean[d];
        for (int k = 1; k < in_order.bins; ++k) v += in_order.centre[static_cast<std::size_t>(d) * in_order.bins + k];
        CHECK(v == doctest::Approx(sig.dof(d)[t]).epsilon(1e-9).scale(1.0));
      }
    }
  }
}

TEST_CASE("windowed: the search in blocks of rows gives the whole search's bits, and generalized needs a generalized database") {
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "s", offset(walk, "Spine", 10)),
                                 lib(3, "squat", "neutral", squat), lib(4, "squat", "s", offset(squat, "Spine", 20))};
  Engine e(clips, "s", window_settings(Method::windowed, 0.3));
  const ScaleIndex& sc = e.db->scales().front();
  REQUIRE(sc.zdA.empty());  // windowed keeps no window phases
  FeatureRows q(150, sc.features.cols());
  for (Eigen::Index r = 0; r < q.rows(); ++r) q.row(r) = sc.features.row(r % sc.features.rows()) * (1.0 + 0.01 * (r % 5));
  WindowSearch whole, rows;
  std::vector<Neighbour> a, b;
  whole.nearest_per_pair(sc, q, a);
  b.resize(a.size());
  for (int q0 = 0; q0 < 150; q0 += WindowSearch::kQueryBlock)
    rows.nearest_per_pair_rows(sc, q, q0, std::min(WindowSearch::kQueryBlock, 150 - q0), b);
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i].window != b[i].window || a[i].distance2 != b[i].distance2;
  CHECK(differ == 0);
  whole.nearest(sc, q, 3, a);
  b.assign(a.size(), Neighbour{});
  for (int q0 = 0; q0 < 150; q0 += WindowSearch::kQueryBlock)
    rows.nearest_rows(sc, q, 3, q0, std::min(WindowSearch::kQueryBlock, 150 - q0), b);
  differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i].window != b[i].window || a[i].distance2 != b[i].distance2;
  CHECK(differ == 0);

  // A generalized job on this (windowed) database is refused by name.
  TransferSettings gen = e.st;
  gen.method = Method::generalized;
  const Status s = e.db->check_settings(gen);
  REQUIRE(!s.ok());
  CHECK(s.error().message.find("no window phases") != std::string::npos);
}
