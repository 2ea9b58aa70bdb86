// Foot plants: contact detection, the skate metric on known cases, and IK cleanup
// that pins planted feet while keeping bone lengths and the root path.
#include <doctest/doctest.h>

#include <cmath>

#include "stylefill/motion/fk.hpp"
#include "stylefill/motion/motion.hpp"
#include "stylefill/motion/procedural.hpp"
#include "stylefill/transfer/foot_plants.hpp"
#include "stylefill/transfer/settings_json.hpp"

using namespace stylefill;
using namespace stylefill::motion;
using namespace stylefill::transfer;

namespace {

// Standing still: every channel constant (the procedural skeleton's neutral pose).
Animation standing(int frames = 90) {
  Animation a;
  a.skeleton = procedural_skeleton();
  a.frame_time = 1.0 / 30;
  a.frame_count = frames;
  a.values.assign(static_cast<std::size_t>(a.skeleton->channel_count()) * frames, 0.0);
  for (int f = 0; f < frames; ++f) a.channel(1)[f] = 93.0;  // root height: feet on the floor
  return a;
}

// Swings both hips (and so the feet) while the root stays put: pure sliding.
void swing_hips(Animation& a, double amplitude_deg) {
  for (const char* name : {"LeftUpLeg", "RightUpLeg"}) {
    const int j = a.skeleton->find(name);
    const int x = a.skeleton->channel_begin(j) + 1;  // Z X Y: the X rotation
    for (int f = 0; f < a.frame_count; ++f) a.channel(x)[f] = amplitude_deg * std::sin(2 * 3.14159265 * f / 30.0);
  }
}

}  // namespace

TEST_CASE("feet: legs are found by name, and a still clip is planted throughout with zero skate") {
  const Animation a = standing();
  auto legs = find_legs(*a.skeleton, {});
  REQUIRE(legs.ok());
  REQUIRE(legs->size() == 2);
  CHECK(a.skeleton->joint((*legs)[0].foot).name == "LeftFoot");
  CHECK(a.skeleton->joint((*legs)[0].knee).name == "LeftLeg");
  CHECK(a.skeleton->joint((*legs)[0].hip).name == "LeftUpLeg");
  const Contacts c = detect_contacts(a, *legs, {});
  CHECK(c.frames_planted() == 2 * a.frame_count);
  CHECK(foot_skate(a, c, skeleton_height(a)) == 0.0);
  FootSettings named;
  named.foot_joints = {"RightFoot"};
  auto one = find_legs(*a.skeleton, named);
  REQUIRE(one.ok());
  CHECK(one->size() == 1);
  named.foot_joints = {"NoSuchFoot"};
  CHECK(!find_legs(*a.skeleton, named).ok());
}

TEST_CASE("feet: legs are found on a namespaced rig (Mixamo's mixamorig:LeftFoot, toe below it), and by a configured namespaced name") {
  std::vector<JointDesc> joints;
  const SkeletonPtr plain = procedural_skeleton();
  for (int j = 0; j < plain->joint_count(); ++j) {
    JointDesc d = plain->joint(j);
    d.name = "mixamorig:" + (d.name == "LeftToe" || d.name == "RightToe" ? d.name + "Base" : d.name);
    joints.push_back(d);
  }
  const auto sk = Skeleton::create(joints, "mixamo");
  REQUIRE(sk.ok());
  auto legs = find_legs(**sk, {});
  REQUIRE(legs.ok());
  REQUIRE(legs->size() == 2);
  CHECK((*legs)[0].name == "mixamorig:LeftFoot");
  CHECK((*sk)->joint((*legs)[0].knee).name == "mixamorig:LeftLeg");
  CHECK((*sk)->joint((*legs)[0].hip).name == "mixamorig:LeftUpLeg");
  CHECK((*legs)[1].name == "mixamorig:RightFoot");
  FootSettings named;
  named.foot_joints = {"mixamorig:RightFoot"};
  auto one = find_legs(**sk, named);
  REQUIRE(one.ok());
  REQUIRE(one->size() == 1);
  CHECK((*one)[0].name == "mixamorig:RightFoot");
}

TEST_CASE("feet: a foot moving fast or high is not planted") {
  Animation a = standing();
  swing_hips(a, 40.0);  // feet swing ~60 cm: fast and lifted
  auto legs = find_legs(*a.skeleton, {});
  REQUIRE(legs.ok());
  const Contacts c = detect_contacts(a, *legs, {});
  CHECK(c.frames_planted() < a.frame_count);  // only near the turning points, if at all
}

TEST_CASE("feet: cleanup pins the planted feet of a sliding clip, keeping bones and the root") {
  const Animation input = standing();
  auto legs = find_legs(*input.skeleton, {});
  REQUIRE(legs.ok());
  const Contacts c = detect_contacts(input, *legs, {});
  Animation out = input;
  swing_hips(out, 6.0);  // the "stylized" clip slides its feet
  const double H = skeleton_height(input);
  const double raw = foot_skate(out, c, H);
  CHECK(raw > 0.05);
  CHECK(remove_foot_sliding(out, c, {}).legs_skipped == 0);
  const double clean = foot_skate(out, c, H);
  MESSAGE("skate raw " << raw << " -> cleaned " << clean << " skeleton heights/s");
  CHECK(clean < 0.02 * raw);
  const auto p_in = world_positions(input), p_out = world_positions(out);
  const int J = input.skeleton->joint_count();
  for (int f = 0; f < out.frame_count; ++f) {
    // The root's ground path is untouched; straight legs at full reach may drop it a hair.
    CHECK(std::hypot(p_out[f * J].x() - p_in[f * J].x(), p_out[f * J].z() - p_in[f * J].z()) < 1e-12);
    CHECK(std::abs(p_out[f * J].y() - p_in[f * J].y()) < 1e-3);
    for (int j = 1; j < J; ++j) {
      const int p = input.skeleton->parent(j);
      REQUIRE(std::abs((p_out[f * J + j] - p_out[f * J + p]).norm() - (p_in[f * J + j] - p_in[f * J + p]).norm()) < 1e-9);
    }
    // Feet back on the input's spot (the mean over the contact of a symmetric swing).
    for (const Leg& leg : *legs) CHECK((p_out[f * J + leg.foot] - p_in[f * J + leg.foot]).norm() < 0.5);
  }
}

namespace {

// A stylized clip whose pelvis rose by `lift` cm over frames 30..60 (a smooth bump, or
// a step) while turning its hips (yaw, ±10°): the planted feet's locks are beyond reach
// of the raised hips, and the turning hips drag an unreached foot sideways.
Animation raised_and_turning(const Animation& input, double lift, bool step = false) {
  Animation out = input;
  for (int f = 0; f < out.frame_count; ++f) {
    const double bump = f < 30 || f > 60 ? 0.0 : step ? 1.0 : std::pow(std::sin(3.14159265 * (f - 30) / 30.0), 2);
    out.channel(1)[f] += lift * bump;
    out.channel(5)[f] = 10.0 * std::sin(2 * 3.14159265 * f / 30.0);  // Z X Y: the Y rotation
  }
  return out;
}

}  // namespace

TEST_CASE("feet: a planted foot out of reach is pinned by lifting it (default), within its limit, and the root never moves") {
  const Animation input = standing();
  auto legs = find_legs(*input.skeleton, {});
  REQUIRE(legs.ok());
  const Contacts c = detect_contacts(input, *legs, {});
  const double H = skeleton_height(input);
  const Animation stylized = raised_and_turning(input, 3.0);
  const double raw = foot_skate(stylized, c, H);

  FootSettings trail_st;  // neither: the unreached feet point at their locks and trail the hips
  trail_st.lift_out_of_reach = false;
  Animation trail = stylized;
  const FootCleanup trailed = remove_foot_sliding(trail, c, trail_st);
  CHECK(trailed.max_foot_lift == 0.0);
  const double trailing = foot_skate(trail, c, H);
  CHECK(trailing > 1e-4);

  // The default lifts the unreached feet: pinned on the ground plane, the root untouched.
  Animation lifted = stylized;
  const FootCleanup lift = remove_foot_sliding(lifted, c, {});
  CHECK(foot_skate(lifted, c, H) < 0.01 * trailing);
  CHECK(lift.max_foot_lift * H > 2.0);   // about the 3 cm the hips rose
  CHECK(lift.max_foot_lift * H < 3.01);
  {
    const auto p_st = world_positions(stylized), p_lift = world_positions(lifted), p_in = world_positions(input);
    const int J = input.skeleton->joint_count(), foot = (*legs)[0].foot;
    double rise = 0;
    for (int f = 0; f < input.frame_count; ++f) {
      CHECK((p_lift[f * J] - p_st[f * J]).norm() < 1e-12);
      rise = std::max(rise, p_lift[f * J + foot].y() - p_in[f * J + foot].y());
    }
    CHECK(rise == doctest::Approx(lift.max_foot_lift * H).epsilon(1e-6));  // the lift is where the foot went
  }
  // The lift stops at the floor + height_threshold, and past it the foot trails again.
  FootSettings low;
  low.height_threshold = 0.01;  // contacts were found with the default; the cap alone changes
  Animation capped_lift = stylized;
  const FootCleanup capped_done = remove_foot_sliding(capped_lift, c, low);
  MESSAGE("capped lift " << capped_done.max_foot_lift << ", skate " << foot_skate(capped_lift, c, H));
  CHECK(capped_done.max_foot_lift == doctest::Approx(0.01).epsilon(1e-6));
  CHECK(foot_skate(capped_lift, c, H) > 0.05 * trailing);

  MESSAGE("skate raw " << raw << ", trailing " << trailing << ", lifted " << foot_skate(lifted, c, H) << "; lift "
                       << lift.max_foot_lift * H << " cm");
}

TEST_CASE("feet: a foot the IK does not hold stays where the transfer put it, the root never moves, and a lift is smooth") {
  // The left leg swings (fast: not planted but at its turning points), the right stands.
  Animation input = standing();
  const int lx = input.skeleton->channel_begin(input.skeleton->find("LeftUpLeg")) + 1;
  for (int f = 0; f < input.frame_count; ++f) input.channel(lx)[f] = 40.0 * std::sin(2 * 3.14159265 * f / 30.0);
  auto legs = find_legs(*input.skeleton, {});
  REQUIRE(legs.ok());
  const Contacts c = detect_contacts(input, *legs, {});
  const Animation stylized = raised_and_turning(input, 3.0, /*step=*/true);
  Animation out = stylized;
  const FootCleanup done = remove_foot_sliding(out, c, {});
  CHECK(done.max_foot_lift > 0);  // the right foot was lifted to reach its lock
  const auto p_st = world_positions(stylized), p_out = world_positions(out);
  const int J = input.skeleton->joint_count(), left = (*legs)[0].foot;
  REQUIRE(input.skeleton->joint(left).name == "LeftFoot");
  const FootSettings fs;
  int free_frames = 0;
  for (int f = 0; f < out.frame_count; ++f) {
    CHECK((p_out[f * J] - p_st[f * J]).norm() < 1e-12);  // the root is where the transfer put it
    bool near_contact = false;  // within blend_frames of a left contact: the IK holds the foot
    for (int g = std::max(0, f - fs.blend_frames); g <= std::min(out.frame_count - 1, f + fs.blend_frames); ++g)
      near_contact |= c.planted[0][g] != 0;
    if (near_contact) continue;
    CHECK((p_out[f * J + left] - p_st[f * J + left]).norm() < 1e-6);
    ++free_frames;
  }
  CHECK(free_frames > 5);  // the check above met free frames
  // The planted right foot rises with the 3 cm step of the hips as a ramp: at most the
  // step times the raised cosine's peak weight over its sum (about 1/9 at ±8 frames:
  // 0.33 cm) per frame, where no smoothing would jump 3 cm; beyond ±2k frames of the
  // step it is where the cleanup without a lift pins it.
  const int right = (*legs)[1].foot;
  REQUIRE(input.skeleton->joint(right).name == "RightFoot");
  FootSettings no_lift;
  no_lift.lift_out_of_reach = false;
  Animation pinned = stylized;
  remove_foot_sliding(pinned, c, no_lift);
  const auto p_pin = world_positions(pinned);
  const int k = static_cast<int>(std::lround(fs.reach_smoothing_seconds * 30));
  double steepest = 0, far_off = 0;
  for (int f = 1; f < out.frame_count; ++f) {
    steepest = std::max(steepest, std::abs(p_out[f * J + right].y() - p_out[(f - 1) * J + right].y()));
    if (f < 30 - 2 * k || f > 60 + 2 * k) far_off = std::max(far_off, (p_out[f * J + right] - p_pin[f * J + right]).norm());
  }
  MESSAGE("steepest lift change " << steepest << " cm/frame, largest lift " << done.max_foot_lift * skeleton_height(input) << " cm");
  CHECK(done.max_foot_lift * skeleton_height(input) > 2.0);
  CHECK(steepest < 0.5);
  CHECK(far_off < 0.05);  // cm: turning hips over straight legs need a hair of lift elsewhere
}

TEST_CASE("feet: two_bone_ik puts the ankle on a reachable target, points it at an unreachable one, and refuses a zero bone") {
  const Eigen::Vector3d H(0, 90, 0), K(0, 50, 5), A(0, 10, 0);
  const Eigen::Matrix3d hip = Eigen::Matrix3d::Identity(), knee = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  // Where the ankle goes: the rotations' change applied to the bones.
  auto ankle = [&](const LegRotations& r) {
    const Eigen::Vector3d k = H + r.hip * hip.transpose() * (K - H);
    return Eigen::Vector3d(k + r.knee * knee.transpose() * (A - K));
  };
  const double l1 = (K - H).norm(), l2 = (A - K).norm();
  for (const Eigen::Vector3d T : {Eigen::Vector3d(10, 20, 15), Eigen::Vector3d(-5, 30, -20), Eigen::Vector3d(0, 12, 1)}) {
    CAPTURE(T.transpose());
    const LegRotations r = two_bone_ik(H, K, A, T, hip, knee, /*soft_reach=*/0.0);
    REQUIRE(r.solved);
    CHECK((ankle(r) - T).norm() < 1e-9);
  }
  // The ankle already on the target: the rotations come back as they were.
  const LegRotations same = two_bone_ik(H, K, A, A, hip, knee, 0.0);
  REQUIRE(same.solved);
  CHECK((same.hip - hip).norm() < 1e-12);
  CHECK((same.knee - knee).norm() < 1e-12);
  // A straight leg (H, K, A on a line) bends about the hip's X axis to reach a nearer target.
  const Eigen::Vector3d Ks(0, 50, 0), As(0, 10, 0), Tn(0, 20, 0);
  const LegRotations bent = two_bone_ik(H, Ks, As, Tn, hip, hip, 0.0);
  REQUIRE(bent.solved);
  const Eigen::Vector3d ks = H + bent.hip * (Ks - H), as = ks + bent.knee * (As - Ks);
  CHECK((as - Tn).norm() < 1e-9);
  CHECK(std::abs(ks.x()) < 1e-9);  // the knee moved in the plane normal to X
  CHECK(std::abs(ks.z()) > 1.0);
  const Eigen::Vector3d far(0, -200, 0);
  const LegRotations r = two_bone_ik(H, K, A, far, hip, knee, 0.0);
  REQUIRE(r.solved);
  const Eigen::Vector3d a = ankle(r);
  CHECK((a - H).normalized().dot((far - H).normalized()) == doctest::Approx(1.0).epsilon(1e-12));
  CHECK((a - H).norm() <= l1 + l2 + 1e-9);
  CHECK_FALSE(two_bone_ik(H, H, A, far, hip, knee, 0.0).solved);
}

TEST_CASE("feet: the lift's settings round-trip through JSON and are range-checked") {
  auto s = settings_from_json(
      nlohmann::json::parse(R"({"feet": {"reach_smoothing_seconds": 0.5, "lift_out_of_reach": false, "soft_reach": 0.1}})"), "t.json");
  REQUIRE(s.ok());
  CHECK(s->feet.soft_reach == 0.1);
  CHECK(FootSettings{}.soft_reach == 0.03);
  CHECK(!s->feet.lift_out_of_reach);
  CHECK(s->feet.reach_smoothing_seconds == 0.5);
  const nlohmann::json back = to_json(*s);
  CHECK_FALSE(back["feet"].contains("max_root_drop"));
  CHECK(back["feet"]["reach_smoothing_seconds"] == 0.5);
  CHECK(back["feet"]["lift_out_of_reach"] == false);
  CHECK(back["feet"]["soft_reach"] == 0.1);
  CHECK(!settings_from_json(nlohmann::json::parse(R"({"feet": {"soft_reach": 0.6}})"), "t.json").ok());
  CHECK(!settings_from_json(nlohmann::json::parse(R"({"feet": {"lift_out_of_reach": 1}})"), "t.json").ok());
  CHECK(!settings_from_json(nlohmann::json::parse(R"({"feet": {"max_root_drop": 0.05}})"), "t.json").ok());  // unknown
  CHECK(!settings_from_json(nlohmann::json::parse(R"({"feet": {"reach_smoothing_seconds": 5}})"), "t.json").ok());
}

TEST_CASE("feet: soft reach straightens a stretched leg without the hard clamp's jerk, and leaves an unstretched pose exact") {
  // Knees bent 30 degrees, feet on the floor; the "stylized" clip raises the root 4 cm
  // over two seconds, past the 2.8 cm the bent legs can give: the IK straightens them.
  Animation input = standing(60);
  for (const char* side : {"Left", "Right"}) {
    const int hip = input.skeleton->find(std::string(side) + "UpLeg"), knee = input.skeleton->find(std::string(side) + "Leg");
    for (int f = 0; f < input.frame_count; ++f) {
      input.channel(input.skeleton->channel_begin(hip) + 1)[f] = -15.0;
      input.channel(input.skeleton->channel_begin(knee) + 1)[f] = 30.0;
    }
  }
  for (int f = 0; f < input.frame_count; ++f) input.channel(1)[f] = 93.0 - 82.0 * (1 - std::cos(15 * 3.14159265358979 / 180));
  auto legs = find_legs(*input.skeleton, {});
  REQUIRE(legs.ok());
  const Contacts c = detect_contacts(input, *legs, {});
  REQUIRE(c.frames_planted() == 2 * input.frame_count);
  Animation raised = input;
  for (int f = 0; f < raised.frame_count; ++f) raised.channel(1)[f] += 4.0 * f / (raised.frame_count - 1);
  auto knee_jerk = [&](double soft) {
    Animation out = raised;
    FootSettings st;
    st.lift_out_of_reach = false;  // the IK alone
    st.soft_reach = soft;
    remove_foot_sliding(out, c, st);
    const auto p = world_positions(out);
    const int J = out.skeleton->joint_count(), k = (*legs)[0].knee;
    double worst = 0;
    for (int f = 3; f < out.frame_count; ++f)
      worst = std::max(worst, (p[f * J + k] - 3 * p[(f - 1) * J + k] + 3 * p[(f - 2) * J + k] - p[(f - 3) * J + k]).norm());
    return worst;
  };
  const double hard = knee_jerk(0.0), soft = knee_jerk(0.03);
  MESSAGE("knee third difference, hard clamp " << hard << " cm, soft reach " << soft << " cm");
  CHECK(soft < 0.25 * hard);
  // Where the IK does not stretch a leg, soft reach changes no bit of the hard clamp's
  // output: the bent input itself, and a straight standing leg at full extension (where a
  // soft reach that ignored the pose would pull the foot up).
  for (const Animation& still : {input, standing(60)}) {
    const Contacts cs = detect_contacts(still, *legs, {});
    Animation soft_out = still, hard_out = still;
    FootSettings hard;
    hard.soft_reach = 0;
    remove_foot_sliding(soft_out, cs, {});
    remove_foot_sliding(hard_out, cs, hard);
    CHECK(soft_out.values == hard_out.values);
  }
}
