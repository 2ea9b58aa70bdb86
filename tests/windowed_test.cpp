// Temporal coherence of the windowed and generalized transfer (delta_smoothing_seconds):
// on a database built to tempt it, two actions whose styles change the posture in
// opposite directions, the per-frame nearest window keeps switching and the change a
// frame gets jumps; smoothed over time it does not. Identity still holds.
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
  for (Method m : {Method::windowed, Method::generalized}) {
    CAPTURE(to_string(m));
    TransferSettings st;
    st.method = m;
    st.window_seconds = {0.5};
    st.foot_cleanup = false;
    st.delta_smoothing_seconds = 0.5;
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
