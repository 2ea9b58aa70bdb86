// Runtime tier: Euler conventions, FK, and the DOF split of motion/motion.hpp on the
// CMU fixture and on every Bandai-Namco clip.
#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "stylefill/bvh/reader.hpp"
#include "stylefill/motion/builder.hpp"
#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/motion.hpp"
#include "stylefill/motion/procedural.hpp"
#include "support.hpp"

using namespace stylefill;
using namespace stylefill::motion;

namespace {
Animation load(const std::string& path) {
  auto doc = bvh::read_bvh_file(path);
  REQUIRE_MESSAGE(doc.ok(), doc.error().to_string());
  auto anim = build_animation(*doc);
  REQUIRE_MESSAGE(anim.ok(), anim.error().to_string());
  return std::move(anim).value();
}

// Largest joint-position difference between two clips over all frames.
double max_fk_error(const Animation& a, const Animation& b) {
  const auto pa = world_positions(a), pb = world_positions(b);
  double worst = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) worst = std::max(worst, (pa[i] - pb[i]).norm());
  return worst;
}

// Round trip through the DOF split; FK must agree within 1e-4 of the skeleton height,
// no DOF may jump more than 180 degrees between frames.
void check_motion_round_trip(const Animation& anim, const std::string& name, MotionSettings settings = {}) {
  CAPTURE(name);
  auto m = decompose(anim, settings);
  REQUIRE_MESSAGE(m.ok(), m.error().to_string());
  for (int d = 0; d < m->dof_count(); ++d) {
    const auto s = m->dof(d);
    for (int f = 1; f < m->frame_count; ++f)
      REQUIRE_MESSAGE(std::abs(s[f] - s[f - 1]) < 180.0, m->dofs[d].label(*anim.skeleton) << " frame " << f);
  }
  const Animation back = compose(*m);
  const double height = skeleton_height(anim);
  REQUIRE(height > 0);
  CHECK(max_fk_error(anim, back) < 1e-4 * height);
}
}  // namespace

TEST_CASE("euler: the six orders follow the BVH convention (intrinsic, listed order)") {
  // R = R_a(90) R_b(90) R_c(0) applied to the c axis, worked out by hand.
  struct Case {
    EulerOrder order;
    Eigen::Vector3d expect;
  };
  const Case cases[] = {
      {{0, 1, 2}, {1, 0, 0}},  {{0, 2, 1}, {-1, 0, 0}}, {{1, 0, 2}, {0, -1, 0}},
      {{1, 2, 0}, {0, 1, 0}},  {{2, 0, 1}, {0, 0, 1}},  {{2, 1, 0}, {0, 0, -1}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.order[0]);
    CAPTURE(c.order[1]);
    const Eigen::Vector3d v = euler_to_matrix(c.order, {90, 90, 0}) * Eigen::Vector3d::Unit(c.order[2]);
    CHECK((v - c.expect).norm() < 1e-12);
  }
  // A single axis by hand: Rz(30) takes x to (cos30, sin30, 0).
  const Eigen::Vector3d x = euler_to_matrix({2, 0, 1}, {30, 0, 0}) * Eigen::Vector3d::UnitX();
  CHECK(x.x() == doctest::Approx(std::sqrt(3.0) / 2));
  CHECK(x.y() == doctest::Approx(0.5));
}

TEST_CASE("euler: matrix_to_euler inverts euler_to_matrix for every order and stays near the hint") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-179, 179), mid(-89, 89);
  const EulerOrder orders[] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const EulerOrder& o : orders)
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d e(ang(rng), mid(rng), ang(rng));
      const Eigen::Matrix3d R = euler_to_matrix(o, e);
      const Eigen::Vector3d back = matrix_to_euler(o, R, e);
      CHECK((back - e).norm() < 1e-8);
      // From a hint 360 degrees away, the same angles plus 360 come back.
      const Eigen::Vector3d shifted = matrix_to_euler(o, R, e + Eigen::Vector3d(360, 0, -360));
      CHECK((shifted - (e + Eigen::Vector3d(360, 0, -360))).norm() < 1e-8);
      // The other triple (a+180, 180-b, c+180) is chosen when the hint is near it.
      const Eigen::Vector3d alt(e[0] + 180, 180 - e[1], e[2] + 180);
      CHECK((matrix_to_euler(o, R, alt) - alt).norm() < 1e-8);
    }
  // Gimbal lock keeps the first angle at the hint and still reproduces the rotation.
  const Eigen::Matrix3d G = euler_to_matrix({2, 0, 1}, {30, 90, 10});
  const Eigen::Vector3d g = matrix_to_euler({2, 0, 1}, G, {25, 90, 0});
  CHECK(g[0] == doctest::Approx(25));
  CHECK((euler_to_matrix({2, 0, 1}, g) - G).norm() < 1e-9);
}

TEST_CASE("fk: a hand-built two-joint chain, and a job whose frames or spans do not fit is refused by validate()") {
  std::vector<JointDesc> joints(2);
  joints[0].name = "root";
  joints[0].channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition, Channel::Zrotation};
  joints[1].name = "tip";
  joints[1].parent = 0;
  joints[1].offset = {1, 0, 0};
  auto sk = Skeleton::create(joints);
  REQUIRE(sk.ok());
  Animation a;
  a.skeleton = *sk;
  a.frame_time = 0.1;
  a.frame_count = 1;
  a.values = {5, 6, 7, 90};
  const auto p = world_positions(a);
  CHECK((p[0] - Eigen::Vector3d(5, 6, 7)).norm() < 1e-12);
  CHECK((p[1] - Eigen::Vector3d(5, 7, 7)).norm() < 1e-12);
  // The job checks its frames and spans before run() writes past them.
  std::vector<Eigen::Vector3d> out(2);
  std::vector<Eigen::Matrix3d> rot(1);
  CHECK(FkJob{&a, 0, 1, out, {}}.validate().ok());
  CHECK(FkJob{&a, 0, 0, {}, {}}.validate().ok());  // no frames, nothing to write
  const auto refused = [](const FkJob& job, const char* says) {
    const Status st = job.validate();
    REQUIRE(!st.ok());
    CHECK_MESSAGE(st.error().message.find(says) != std::string::npos, st.error().message);
  };
  refused(FkJob{nullptr, 0, 1, out, {}}, "no animation");
  refused(FkJob{&a, 1, 1, out, {}}, "outside the clip's 1");
  refused(FkJob{&a, -1, 1, out, {}}, "outside the clip's 1");
  refused(FkJob{&a, 0, 2, out, {}}, "outside the clip's 1");
  refused(FkJob{&a, 0, 1, std::span(out).first(1), {}}, "fewer than 2 entries");
  refused(FkJob{&a, 0, 1, out, rot}, "fewer than 2 entries");
}

TEST_CASE("skeleton: create checks depth-first order, not only parent before child") {
  const auto make = [](std::vector<int> parents) {
    std::vector<JointDesc> joints(parents.size());
    for (std::size_t i = 0; i < parents.size(); ++i) {
      joints[i].name = "j" + std::to_string(i);
      joints[i].parent = parents[i];
    }
    return Skeleton::create(joints, "t.bvh");
  };
  // Depth-first: each parent is the previous joint or one of its ancestors.
  for (const auto& ok : std::vector<std::vector<int>>{{-1}, {-1, 0, 1, 0, 3}, {-1, 0, 1, 2, 1, 0, 5, 5}}) {
    const auto sk = make(ok);
    CHECK_MESSAGE(sk.ok(), sk.error().to_string());
  }
  // Parent before child, but not depth-first: j4's parent j2 was closed by j3 (a child of j0).
  const auto bad = make({-1, 0, 1, 0, 2});
  REQUIRE(!bad.ok());
  CHECK(bad.error().message == "joint 'j4' is not in depth-first order: its parent 'j2' was closed by a joint before it");
  CHECK(!make({-1, 0, 0, 1}).ok());  // j3 under j1 after j2 (a sibling of j1)
  CHECK(!make({-1, 1}).ok());        // parent after child
  CHECK(!make({-1, -1}).ok());       // a second root
}

TEST_CASE("motion: CMU fixture round trip and a ±180 unwrap on its root") {
  const Animation anim = load(test::fixture("cmu_small.bvh").string());
  check_motion_round_trip(anim, "cmu_small.bvh");
  MotionSettings euler;
  euler.rotations = RotationDofs::euler;
  check_motion_round_trip(anim, "cmu_small.bvh", euler);
  auto m = decompose(anim);
  REQUIRE(m.ok());
  CHECK(m->root_joint == 0);
  CHECK(m->root_has_translation);
  CHECK(m->root_has_rotation);
  // The root's Zrotation flips 179.5 / -179.6 each frame; the heading must not jump.
  for (int f = 1; f < m->frame_count; ++f) CHECK(std::abs(m->heading[f] - m->heading[f - 1]) < 20);
}

TEST_CASE("motion: every Bandai clip round-trips through the DOF split, with bone lengths constant") {
  const auto files = test::bandai_files();
  if (files.empty()) return;
  int raw_jumps = 0;
  for (const auto& f : files) {
    const Animation anim = load(f.string());
    check_motion_round_trip(anim, f.filename().string());  // log-map rotation DOFs
    MotionSettings euler;
    euler.rotations = RotationDofs::euler;  // Euler channels: the ±180 flips unwrapped
    check_motion_round_trip(anim, f.filename().string(), euler);
    // Bone lengths: distance joint-parent is the same in every frame.
    const auto pos = world_positions(anim);
    const int J = anim.skeleton->joint_count();
    const double h = skeleton_height(anim);
    CHECK(h > 100);  // centimetres: a standing adult
    CHECK(h < 250);
    for (int j = 2; j < J; ++j) {
      const int p = anim.skeleton->parent(j);
      const double l0 = (pos[j] - pos[p]).norm();
      for (int fr = 1; fr < anim.frame_count; ++fr)
        REQUIRE(std::abs((pos[fr * J + j] - pos[fr * J + p]).norm() - l0) < 1e-6 * h);
    }
    // Count raw channel jumps over 180 degrees: the data has them, the DOFs must not.
    for (int c = 0; c < anim.skeleton->channel_count(); ++c)
      for (int fr = 1; fr < anim.frame_count; ++fr)
        if (std::abs(anim.at(c, fr) - anim.at(c, fr - 1)) > 180) ++raw_jumps;
  }
  MESSAGE("raw channel jumps over 180 degrees in the Bandai data: " << raw_jumps);
  CHECK(raw_jumps > 0);  // the unwrap above is tested on real flips
}

TEST_CASE("motion: Bandai root path and heading are kept aside, untouched by DOF edits") {
  const auto files = test::bandai_files();
  if (files.empty()) return;
  const Animation anim = load((files.front().parent_path() / "dataset-1_walk_normal_001.bvh").string());
  auto m = decompose(anim);
  REQUIRE(m.ok());
  REQUIRE(m->root_joint == anim.skeleton->find("Hips"));
  // joint_Root's channels are constant: kept aside verbatim.
  for (int c = 0; c < 6; ++c)
    CHECK(std::find(m->fixed_channels.begin(), m->fixed_channels.end(), c) != m->fixed_channels.end());
  // The walk covers ground, and turns little.
  const double dx = m->path_a.back() - m->path_a.front(), dz = m->path_b.back() - m->path_b.front();
  CHECK(std::hypot(dx, dz) > 50);
  // Perturb every DOF strongly; the path and heading of the composed clip must not move.
  Motion edited = *m;
  for (int d = 0; d < edited.dof_count(); ++d)
    for (int f = 0; f < edited.frame_count; ++f) edited.dof(d)[f] += 5.0 * std::sin(0.1 * f + d);
  const Animation out = compose(edited);
  auto m2 = decompose(out);
  REQUIRE(m2.ok());
  for (int f = 0; f < m->frame_count; ++f) {
    REQUIRE(std::abs(m2->path_a[f] - m->path_a[f]) < 1e-9);
    REQUIRE(std::abs(m2->path_b[f] - m->path_b[f]) < 1e-9);
    REQUIRE(std::abs(m2->heading[f] - m->heading[f]) < 1e-7);
    // and the edit itself survives the trip
    REQUIRE(std::abs(m2->dof(0)[f] - edited.dof(0)[f]) < 1e-7);
  }
}

TEST_CASE("motion (Bandai): a fixed channel holding one value is stored once, one that varies below epsilon or in the sign of zero per frame, all composed back bit for bit") {
  const auto files = test::bandai_files();
  if (files.empty()) return;
  Animation a = load(files.front().string());
  const Skeleton& sk = *a.skeleton;
  const int knee = sk.find("LowerLeg_L");
  REQUIRE_MESSAGE(knee > 0, "no LowerLeg_L joint in " << files.front());
  // The knee's X position channel (a bone offset, constant in every Bandai clip), nudged
  // by far less than constant_epsilon: still fixed, but no longer one value.
  int nudged = -1;
  for (std::size_t k = 0; k < sk.channels(knee).size(); ++k)
    if (sk.channels(knee)[k] == bvh::Channel::Xposition) nudged = sk.channel_begin(knee) + static_cast<int>(k);
  REQUIRE(nudged >= 0);
  for (int f = 0; f < a.frame_count; ++f) a.channel(nudged)[f] += 1e-12 * f;
  // The knee's Z offset as +0.0 with one frame of -0.0: equal as values, not as bits.
  int signed_zero = -1;
  for (std::size_t k = 0; k < sk.channels(knee).size(); ++k)
    if (sk.channels(knee)[k] == bvh::Channel::Zposition) signed_zero = sk.channel_begin(knee) + static_cast<int>(k);
  REQUIRE(signed_zero >= 0);
  for (int f = 0; f < a.frame_count; ++f) a.channel(signed_zero)[f] = f == 3 ? -0.0 : 0.0;
  auto m = decompose(a, {}, nullptr);
  REQUIRE(m.ok());
  const int F = a.frame_count;
  std::size_t per_frame = 0, once = 0;
  for (std::size_t k = 0; k < m->fixed_channels.size(); ++k) {
    const std::size_t n = m->fixed_begin[k + 1] - m->fixed_begin[k];
    CHECK((n == 1 || n == static_cast<std::size_t>(F)));
    (n == 1 ? once : per_frame) += 1;
    if (m->fixed_channels[k] == nudged || m->fixed_channels[k] == signed_zero) CHECK(n == static_cast<std::size_t>(F));
  }
  CHECK(per_frame >= 2);
  CHECK(once >= 40);  // the other 20 joints' bone offsets, 3 channels each
  CHECK(m->fixed_values.size() == once + per_frame * F);
  const Animation back = compose(*m);
  for (std::size_t k = 0; k < m->fixed_channels.size(); ++k) {
    const int c = m->fixed_channels[k];
    for (int f = 0; f < F; ++f) REQUIRE(std::bit_cast<std::uint64_t>(back.at(c, f)) == std::bit_cast<std::uint64_t>(a.at(c, f)));
  }
}
