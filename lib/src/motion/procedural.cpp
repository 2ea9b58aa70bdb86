#include "stylefill/motion/procedural.hpp"
#include "stylefill/base/dmath.hpp"

#include <cmath>
#include <numbers>

namespace stylefill::motion {

namespace {
constexpr double kPi = std::numbers::pi;
const std::vector<Channel> kRot = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};

JointDesc joint(std::string name, int parent, Eigen::Vector3d offset, bool end = false,
                Eigen::Vector3d end_offset = Eigen::Vector3d::Zero()) {
  JointDesc j;
  j.name = std::move(name);
  j.parent = parent;
  j.offset = offset;
  j.channels = kRot;
  if (end) j.end_site = end_offset;
  return j;
}

// One sinusoidal DOF track: value(t) = mean + amp·cos(2π·mult·f·t + phase).
struct Track {
  const char* joint;
  int axis;  // rotation axis
  double mean, amp, mult, phase;
};

struct ActionDef {
  const char* name;
  double freq;                 // Hz
  double speed;                // cm/s forward (+Z)
  double bob;                  // cm of root height oscillation at 2·freq
  std::vector<Track> tracks;
};

const std::vector<ActionDef>& actions() {
  static const std::vector<ActionDef> defs = {
      {"walk", 1.0, 120.0, 2.0,
       {{"LeftUpLeg", 0, 0, 25, 1, 0}, {"RightUpLeg", 0, 0, 25, 1, kPi},
        {"LeftLeg", 0, 20, 20, 1, -kPi / 2}, {"RightLeg", 0, 20, 20, 1, kPi / 2},
        {"LeftArm", 0, 0, 15, 1, kPi}, {"RightArm", 0, 0, 15, 1, 0},
        {"LeftForeArm", 0, -15, 5, 1, kPi}, {"RightForeArm", 0, -15, 5, 1, 0},
        {"Spine", 1, 0, 5, 1, 0}, {"Chest", 1, 0, 4, 1, kPi}, {"Head", 0, 0, 2, 2, 0}}},
      {"march", 0.9, 90.0, 3.0,
       {{"LeftUpLeg", 0, -20, 35, 1, 0}, {"RightUpLeg", 0, -20, 35, 1, kPi},
        {"LeftLeg", 0, 30, 30, 1, -kPi / 2}, {"RightLeg", 0, 30, 30, 1, kPi / 2},
        {"LeftArm", 0, 0, 15, 1, kPi}, {"RightArm", 0, 0, 15, 1, 0},
        {"LeftForeArm", 0, -20, 5, 1, kPi}, {"RightForeArm", 0, -20, 5, 1, 0},
        {"Spine", 1, 0, 4, 1, 0}, {"Head", 0, 0, 2, 2, 0}}},
      {"wave", 1.5, 0.0, 0.5,
       {{"RightArm", 2, 100, 10, 1, 0}, {"RightForeArm", 2, 30, 30, 1, 0},
        {"LeftArm", 0, 0, 3, 0.5, 0}, {"Spine", 2, 0, 3, 1, 0}, {"Head", 1, 0, 5, 0.5, 0},
        {"LeftUpLeg", 0, 0, 2, 0.5, 0}, {"RightUpLeg", 0, 0, 2, 0.5, kPi}}},
      {"squat", 0.5, 0.0, 0.0,
       {{"LeftUpLeg", 0, -45, 45, 1, kPi}, {"RightUpLeg", 0, -45, 45, 1, kPi},
        {"LeftLeg", 0, 60, 60, 1, 0}, {"RightLeg", 0, 60, 60, 1, 0},
        {"LeftFoot", 0, -15, 15, 1, kPi}, {"RightFoot", 0, -15, 15, 1, kPi},
        {"LeftArm", 0, -40, 40, 1, kPi}, {"RightArm", 0, -40, 40, 1, kPi}, {"Spine", 0, 10, 10, 1, 0}}},
      {"kick", 0.7, 0.0, 0.0,
       {{"RightUpLeg", 0, -30, 40, 1, 0}, {"RightLeg", 0, 35, 35, 1, kPi / 2},
        {"LeftArm", 0, 0, 20, 1, kPi}, {"RightArm", 0, 0, 20, 1, 0}, {"Spine", 0, 5, 8, 1, kPi},
        {"LeftUpLeg", 0, 0, 5, 1, kPi}, {"Head", 0, 0, 3, 1, 0}}},
  };
  return defs;
}
}  // namespace

SkeletonPtr procedural_skeleton() {
  static const SkeletonPtr sk = [] {
    std::vector<JointDesc> j;
    j.push_back(joint("Hips", -1, {0, 0, 0}));
    j[0].channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition,
                     Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
    j.push_back(joint("Spine", 0, {0, 10, 0}));            // 1
    j.push_back(joint("Chest", 1, {0, 12, 0}));            // 2
    j.push_back(joint("Neck", 2, {0, 14, 0}));             // 3
    j.push_back(joint("Head", 3, {0, 8, 0}, true, {0, 12, 0}));  // 4
    j.push_back(joint("LeftShoulder", 2, {4, 11, 0}));     // 5
    j.push_back(joint("LeftArm", 5, {12, 0, 0}));          // 6
    j.push_back(joint("LeftForeArm", 6, {0, -28, 0}));     // 7
    j.push_back(joint("LeftHand", 7, {0, -25, 0}, true, {0, -8, 0}));  // 8
    j.push_back(joint("RightShoulder", 2, {-4, 11, 0}));   // 9
    j.push_back(joint("RightArm", 9, {-12, 0, 0}));        // 10
    j.push_back(joint("RightForeArm", 10, {0, -28, 0}));   // 11
    j.push_back(joint("RightHand", 11, {0, -25, 0}, true, {0, -8, 0}));  // 12
    j.push_back(joint("LeftUpLeg", 0, {9, -5, 0}));        // 13
    j.push_back(joint("LeftLeg", 13, {0, -42, 0}));        // 14
    j.push_back(joint("LeftFoot", 14, {0, -40, 0}));       // 15
    j.push_back(joint("LeftToe", 15, {0, -6, 12}, true, {0, 0, 6}));  // 16
    j.push_back(joint("RightUpLeg", 0, {-9, -5, 0}));      // 17
    j.push_back(joint("RightLeg", 17, {0, -42, 0}));       // 18
    j.push_back(joint("RightFoot", 18, {0, -40, 0}));      // 19
    j.push_back(joint("RightToe", 19, {0, -6, 12}, true, {0, 0, 6}));  // 20
    auto r = Skeleton::create(std::move(j), "procedural");
    assert(r.ok());
    return r.value();
  }();
  return sk;
}

std::vector<std::string> procedural_actions() {
  std::vector<std::string> out;
  for (const auto& a : actions()) out.push_back(a.name);
  return out;
}

Result<Animation> procedural_action(const std::string& action, double seconds, double fps, int take) {
  const ActionDef* def = nullptr;
  for (const auto& a : actions())
    if (action == a.name) def = &a;
  if (!def) return make_error(ErrorCode::not_found, "unknown procedural action '" + action + "'");
  if (!(seconds > 0) || !(fps > 0)) return make_error(ErrorCode::usage, "seconds and fps must be positive");
  const SkeletonPtr sk = procedural_skeleton();
  Animation a;
  a.skeleton = sk;
  a.frame_time = 1.0 / fps;
  a.frame_count = std::max(2, static_cast<int>(std::lround(seconds * fps)));
  a.values.assign(static_cast<std::size_t>(sk->channel_count()) * a.frame_count, 0.0);
  // Takes differ a little in pace and phase, deterministically.
  const double pace = 1.0 + 0.03 * (take - 1);
  const double shift = 0.4 * (take - 1);
  const double f0 = def->freq * pace;
  const double leg = 93.0;  // standing root height (cm)
  for (int f = 0; f < a.frame_count; ++f) {
    const double t = f * a.frame_time;
    a.channel(0)[f] = 0.0;
    a.channel(1)[f] = leg - def->bob + def->bob * dmath::cos(2 * kPi * 2 * f0 * t + 2 * shift);
    a.channel(2)[f] = def->speed * t;
    a.channel(4)[f] = 3.0 * dmath::cos(2 * kPi * f0 * t + shift);  // slight pelvis pitch
    for (const Track& tr : def->tracks) {
      const int j = sk->find(tr.joint);
      assert(j >= 0);
      // Rotation channels are Z X Y: axis X -> +1, Y -> +2, Z -> +0.
      const int slot = tr.axis == 2 ? 0 : tr.axis == 0 ? 1 : 2;
      a.channel(sk->channel_begin(j) + slot)[f] += tr.mean + tr.amp * dmath::cos(2 * kPi * tr.mult * f0 * t + tr.phase + shift);
    }
  }
  return a;
}

std::vector<ProceduralStyle> procedural_styles() {
  return {
      {"proud", {{"Spine", 0, -8, 1.0}, {"Chest", 0, -6, 1.0}, {"Neck", 0, -6, 1.0}, {"Arm", 0, 0, 1.4}}},
      {"tired", {{"Spine", 0, 15, 0.8}, {"Neck", 0, 12, 1.0}, {"Head", 0, 10, 1.0}, {"Arm", -1, 0, 0.5}, {"Leg", -1, 0, 0.7}}},
      {"angry", {{"Arm", -1, 0, 1.8}, {"ForeArm", 0, -20, 1.0}, {"Chest", 0, 5, 1.3}}},
  };
}

Result<ProceduralStyle> procedural_style(const std::string& name) {
  for (auto& s : procedural_styles())
    if (s.name == name) return s;
  return make_error(ErrorCode::not_found, "unknown procedural style '" + name + "'");
}

Result<Animation> apply_style(const Animation& anim, const ProceduralStyle& style) {
  // The operators are defined on Euler channels, which the procedural clips animate.
  MotionSettings euler;
  euler.rotations = RotationDofs::euler;
  SF_ASSIGN(Motion m, decompose(anim, euler));
  const Skeleton& sk = *anim.skeleton;
  for (int d = 0; d < m.dof_count(); ++d) {
    const DofInfo& info = m.dofs[d];
    if (info.kind != DofKind::rotation) continue;
    const int axis = bvh::channel_axis(sk.channel(info.channel));
    for (const DofEdit& e : style.edits) {
      if (sk.joint(info.joint).name.find(e.joint_match) == std::string::npos) continue;
      if (e.axis >= 0 && e.axis != axis) continue;
      auto s = m.dof(d);
      double mean = 0;
      for (double v : s) mean += v / s.size();
      for (double& v : s) v = mean + e.mean_shift + e.amp_scale * (v - mean);
    }
  }
  return compose(m);
}

}  // namespace stylefill::motion
