#include "stylefill/transfer/foot_plants.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>
#include <numbers>

#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/base/dmath.hpp"
#include "stylefill/motion/angle_axis.hpp"

namespace stylefill::transfer {

using motion::Animation;
using motion::Skeleton;

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void set_local_rotation(Animation& a, int j, int f, const Eigen::Matrix3d& R) {
  const motion::JointChannels jc = motion::joint_channels(*a.skeleton, j);
  if (!jc.euler3) return;
  const auto& chan = jc.rotations;
  const Eigen::Vector3d near(a.at(chan[0], f), a.at(chan[1], f), a.at(chan[2], f));
  const Eigen::Vector3d e = motion::matrix_to_euler(jc.order, R, near);
  for (int n = 0; n < 3; ++n) a.channel(chan[n])[f] = e[n];
}

std::vector<std::pair<int, int>> segments(const std::vector<char>& planted) {
  std::vector<std::pair<int, int>> out;
  const int F = static_cast<int>(planted.size());
  for (int f = 0; f < F;) {
    if (!planted[f]) {
      ++f;
      continue;
    }
    int e = f;
    while (e + 1 < F && planted[e + 1]) ++e;
    out.push_back({f, e});
    f = e + 1;
  }
  return out;
}

Eigen::Vector2d horizontal(const Eigen::Vector3d& p, int up) { return {p[(up + 1) % 3], p[(up + 2) % 3]}; }

// The IK's weight at frame f: 1 inside a contact, ramping to 0 over `blend` frames
// outside it, with the contact it comes from (-1: none near). `segs` are in time order.
// Toward a neighbouring contact the ramp is at most half the free frames between them,
// so the two ramps never overlap and the target never jumps from one lock to the next.
std::pair<double, int> lock_weight(const std::vector<std::pair<int, int>>& segs, int f, int blend) {
  double w = 0;
  int seg = -1;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const bool before = f < segs[k].first, after = f > segs[k].second;
    const int dist = before ? segs[k].first - f : after ? f - segs[k].second : 0;
    int ramp = blend;
    if (before && k > 0) ramp = std::min(ramp, (segs[k].first - segs[k - 1].second - 2) / 2);
    if (after && k + 1 < segs.size()) ramp = std::min(ramp, (segs[k + 1].first - segs[k].second - 2) / 2);
    const double wk = dist == 0 ? 1.0 : dist <= ramp ? 1.0 - double(dist) / (ramp + 1) : 0.0;
    if (wk > w) {
      w = wk;
      seg = static_cast<int>(k);
    }
  }
  return {w, seg};
}

// The hip–ankle distance the IK bends the leg to for a target `raw` away, when the leg
// spans `now`: clamped to what the bones can span and, where the IK stretches the leg past
// both `now` and (1 − soft) of full extension, approaching full extension exponentially
// (value and slope continuous). The pose the transfer gave is never softened: a leg the
// IK does not stretch keeps its exact reach.
double ik_reach(double raw, double now, double l1, double l2, double soft) {
  const double lo = std::abs(l1 - l2) + 1e-6, full = l1 + l2 - 1e-6;
  const double knee = std::max((1 - soft) * full, now);
  if (soft <= 0 || raw <= knee || knee >= full) return std::clamp(raw, lo, full);
  return knee + (full - knee) * (1 - dmath::exp(-(raw - knee) / (full - knee)));
}

// Per contact: the stylized foot's mean position over it, at the input's mean height.
std::vector<Eigen::Vector3d> contact_locks(std::span<const Eigen::Vector3d> pos, int J, int foot,
                                          const std::vector<std::pair<int, int>>& segs,
                                          const std::vector<double>& input_height, int up) {
  std::vector<Eigen::Vector3d> lock;
  for (auto [s, e] : segs) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    double h = 0;
    for (int f = s; f <= e; ++f) {
      m += pos[static_cast<std::size_t>(f) * J + foot];
      h += input_height[f];
    }
    m /= (e - s + 1);
    m[up] = h / (e - s + 1);
    lock.push_back(m);
  }
  return lock;
}

// How far (world units, >= 0) a target T must go straight up for an ankle on a leg of
// length `reach` below a hip at H to touch it: 0 when it already can, or when no
// vertical move would (T out of reach sideways, or above the hip).
double reach_deficit(const Eigen::Vector3d& H, const Eigen::Vector3d& T, double reach, int up) {
  if ((T - H).norm() <= reach) return 0.0;
  const double h = horizontal(T - H, up).norm();
  return h < reach ? std::max(0.0, H[up] - std::sqrt(reach * reach - h * h) - T[up]) : 0.0;
}

// Smooths a per-frame need (a foot lift) so that it never falls below what a frame needs: a running
// maximum over ±k frames, then a raised-cosine average over the same ±k (each averaged
// value is a maximum over a window that holds the frame). A need reaches ±2k frames.
std::vector<double> smooth_need(const std::vector<double>& need, int k) {
  const int F = static_cast<int>(need.size());
  std::vector<double> weight(2 * static_cast<std::size_t>(k) + 1);
  for (int d = -k; d <= k; ++d) weight[d + k] = 0.5 * (1 + dmath::cos(std::numbers::pi * d / (k + 1)));
  std::vector<double> peak(F, 0.0), out(F, 0.0);
  for (int f = 0; f < F; ++f)
    for (int g = std::max(0, f - k); g <= std::min(F - 1, f + k); ++g) peak[f] = std::max(peak[f], need[g]);
  for (int f = 0; f < F; ++f) {
    double sum = 0, wsum = 0;
    for (int g = std::max(0, f - k); g <= std::min(F - 1, f + k); ++g) {
      sum += weight[g - f + k] * peak[g];
      wsum += weight[g - f + k];
    }
    out[f] = sum / wsum;
  }
  return out;
}

}  // namespace

int Contacts::frames_planted() const {
  int n = 0;
  for (const auto& leg : planted) n += static_cast<int>(std::count(leg.begin(), leg.end(), 1));
  return n;
}

Result<std::vector<Leg>> find_legs(const Skeleton& sk, const FootSettings& settings) {
  std::vector<Leg> legs;
  auto add = [&](int foot) -> Status {
    const int knee = sk.parent(foot);
    const int hip = knee >= 0 ? sk.parent(knee) : -1;
    if (hip < 0) return make_error(ErrorCode::validation, "foot joint '" + sk.joint(foot).name + "' has no knee and hip above it");
    legs.push_back({hip, knee, foot, sk.joint(foot).name});
    return {};
  };
  if (!settings.foot_joints.empty()) {
    for (const auto& name : settings.foot_joints) {
      const int j = sk.find(name);
      if (j < 0) return make_error(ErrorCode::not_found, "foot joint '" + name + "' is not in the skeleton");
      SF_TRY(add(j));
    }
    return legs;
  }
  for (int j = 0; j < sk.joint_count(); ++j) {
    const std::string n = lower(sk.joint(j).name);
    if (n.find("foot") == std::string::npos && n.find("ankle") == std::string::npos) continue;
    // Skip a "foot" joint under another foot joint (e.g. LeftFootToe).
    const int p = sk.parent(j);
    if (p >= 0) {
      const std::string pn = lower(sk.joint(p).name);
      if (pn.find("foot") != std::string::npos || pn.find("ankle") != std::string::npos) continue;
    }
    if (sk.parent(j) >= 0 && sk.parent(sk.parent(j)) >= 0) SF_TRY(add(j));
  }
  return legs;
}

Contacts detect_contacts(const Animation& anim, const std::vector<Leg>& legs, const FootSettings& st,
                         std::span<const Eigen::Vector3d> positions) {
  Contacts c;
  c.legs = legs;
  const int F = anim.frame_count, J = anim.skeleton->joint_count(), up = st.up_axis;
  const std::vector<Eigen::Vector3d> own = positions.empty() ? motion::world_positions(anim) : std::vector<Eigen::Vector3d>{};
  const std::span<const Eigen::Vector3d> pos = positions.empty() ? std::span<const Eigen::Vector3d>(own) : positions;
  assert(pos.size() == static_cast<std::size_t>(F) * J);
  const double H = motion::skeleton_height(anim);
  for (const Leg& leg : legs) {
    std::vector<char> planted(F, 0);
    std::vector<double> height(F);
    double floor = std::numeric_limits<double>::infinity();
    for (int f = 0; f < F; ++f) {
      height[f] = pos[static_cast<std::size_t>(f) * J + leg.foot][up];
      floor = std::min(floor, height[f]);
    }
    for (int f = 0; f < F; ++f) {
      const int a = std::max(0, f - 1), b = std::min(F - 1, f + 1);
      const double dt = (b - a) * anim.frame_time;
      const double speed = dt > 0 ? (horizontal(pos[static_cast<std::size_t>(b) * J + leg.foot], up) -
                                     horizontal(pos[static_cast<std::size_t>(a) * J + leg.foot], up)).norm() / dt
                                  : 0.0;
      planted[f] = (height[f] - floor < st.height_threshold * H) && (speed < st.speed_threshold * H);
    }
    for (auto [s, e] : segments(planted))
      if (e - s + 1 < st.min_contact_frames) std::fill(planted.begin() + s, planted.begin() + e + 1, 0);
    c.planted.push_back(std::move(planted));
    c.foot_height.push_back(std::move(height));
  }
  return c;
}

double foot_skate(const Animation& anim, const Contacts& c, double height, int up,
                  std::span<const Eigen::Vector3d> positions) {
  const int F = anim.frame_count, J = anim.skeleton->joint_count();
  const std::vector<Eigen::Vector3d> own = positions.empty() ? motion::world_positions(anim) : std::vector<Eigen::Vector3d>{};
  const std::span<const Eigen::Vector3d> pos = positions.empty() ? std::span<const Eigen::Vector3d>(own) : positions;
  assert(pos.size() == static_cast<std::size_t>(F) * J);
  double sum = 0;
  int n = 0;
  for (std::size_t l = 0; l < c.legs.size(); ++l)
    for (int f = 1; f < F; ++f)
      if (c.planted[l][f] && c.planted[l][f - 1]) {
        const int foot = c.legs[l].foot;
        sum += (horizontal(pos[static_cast<std::size_t>(f) * J + foot], up) -
                horizontal(pos[static_cast<std::size_t>(f - 1) * J + foot], up)).norm() / anim.frame_time;
        ++n;
      }
  return n && height > 0 ? sum / n / height : 0.0;
}

LegRotations two_bone_ik(const Eigen::Vector3d& H, const Eigen::Vector3d& K, const Eigen::Vector3d& A,
                         const Eigen::Vector3d& T, const Eigen::Matrix3d& hip, const Eigen::Matrix3d& knee,
                         double soft_reach) {
  const double l1 = (K - H).norm(), l2 = (A - K).norm();
  if (l1 < 1e-9 || l2 < 1e-9) return {hip, knee, false};
  const double d = ik_reach((T - H).norm(), (A - H).norm(), l1, l2, soft_reach);
  // Knee: rotate the shin in the leg's plane to get hip–ankle distance d.
  const Eigen::Vector3d u = H - K, v = A - K;
  Eigen::Vector3d n = u.cross(v);
  if (n.norm() < 1e-9 * l1 * l2) n = hip * Eigen::Vector3d::UnitX();  // straight leg
  n.normalize();
  const double cur = dmath::acos(std::clamp(u.dot(v) / (l1 * l2), -1.0, 1.0));
  const double want = dmath::acos(std::clamp((l1 * l1 + l2 * l2 - d * d) / (2 * l1 * l2), -1.0, 1.0));
  const Eigen::Matrix3d dK = motion::angle_axis_matrix(want - cur, n);
  const Eigen::Vector3d A1 = K + dK * v;
  // Hip: swing the whole leg so the ankle points at the target.
  const Eigen::Matrix3d dH = Eigen::Quaterniond::FromTwoVectors(A1 - H, T - H).toRotationMatrix();
  return {dH * hip, dH * dK * knee, true};
}

namespace {

// Per frame, how far leg l's lock is lifted (world units): what each contact frame needs
// to reach it from the hip, smoothed (never below the need), at most to the input foot's
// floor + height_threshold × `height`. `chain` is ancestor_chain of the foot.
std::vector<double> lock_lift(const Animation& anim, const Contacts& c, std::size_t l,
                              const std::vector<std::pair<int, int>>& segs, const std::vector<Eigen::Vector3d>& locks,
                              const std::vector<int>& chain, const FootSettings& st, double height,
                              std::vector<Eigen::Vector3d>& pos, std::vector<Eigen::Matrix3d>& rot) {
  const int F = anim.frame_count, up = st.up_axis;
  const Leg& leg = c.legs[l];
  const int smoothing_k = static_cast<int>(
      std::clamp(std::round(st.reach_smoothing_seconds / anim.frame_time), 0.0, static_cast<double>(F)));
  std::vector<double> need(F, 0.0), lift(F, 0.0);
  for (int f = 0; f < F; ++f) {
    if (!c.planted[l][f]) continue;
    const auto [w, seg] = lock_weight(segs, f, st.blend_frames);
    motion::chain_transforms(anim, f, chain, pos, rot);
    const double reach =
        (pos[leg.knee] - pos[leg.hip]).norm() + (pos[leg.foot] - pos[leg.knee]).norm() - 2e-6;  // inside the IK's clamp
    need[f] = reach_deficit(pos[leg.hip], locks[seg], reach, up);
  }
  if (*std::max_element(need.begin(), need.end()) > 0) lift = smooth_need(need, smoothing_k);
  const double floor = *std::min_element(c.foot_height[l].begin(), c.foot_height[l].end());
  const double contact_height = st.height_threshold * height;
  for (int f = 0; f < F; ++f) {
    const auto [w, seg] = lock_weight(segs, f, st.blend_frames);
    lift[f] = seg < 0 ? 0.0 : std::min(lift[f], std::max(0.0, floor + contact_height - locks[seg][up]));
  }
  return lift;
}

}  // namespace

FootCleanup remove_foot_sliding(Animation& anim, const Contacts& c, const FootSettings& st,
                                std::span<const Eigen::Vector3d> positions) {
  const Skeleton& sk = *anim.skeleton;
  const int F = anim.frame_count, J = sk.joint_count(), up = st.up_axis;
  FootCleanup result;
  const double height = F > 0 ? motion::skeleton_height(anim) : 0.0;
  std::vector<Eigen::Vector3d> pos(J);
  std::vector<Eigen::Matrix3d> rot(J);
  // World positions before any leg is cleaned; a leg's foot keeps them while no earlier
  // cleaned leg's hip is its ancestor (legs are disjoint chains in a humanoid).
  std::vector<Eigen::Vector3d> initial;
  if (positions.empty()) initial = motion::world_positions(anim);
  const std::span<const Eigen::Vector3d> start = positions.empty() ? std::span<const Eigen::Vector3d>(initial) : positions;
  assert(start.size() == static_cast<std::size_t>(F) * J);
  auto below = [&](int joint, int ancestor) {
    for (int j = joint; j >= 0; j = sk.parent(j))
      if (j == ancestor) return true;
    return false;
  };
  std::vector<int> cleaned_hips;
  for (std::size_t l = 0; l < c.legs.size(); ++l) {
    const Leg& leg = c.legs[l];
    // The IK bends legs with three rotation channels on hip, knee and foot.
    const bool bendable = motion::joint_channels(sk, leg.hip).euler3 && motion::joint_channels(sk, leg.knee).euler3 &&
                          motion::joint_channels(sk, leg.foot).euler3;
    result.legs_skipped += !bendable;
    const std::vector<std::pair<int, int>> segs = bendable ? segments(c.planted[l]) : std::vector<std::pair<int, int>>{};
    if (segs.empty()) continue;
    const std::vector<int> chain = motion::ancestor_chain(sk, leg.foot);  // hip and knee are on it
    // The locks, from the positions before the cleanup; a leg below an earlier cleaned
    // leg's hip moved with it, so its locks come from the positions after that cleanup.
    bool moved = false;
    for (int h : cleaned_hips) moved |= below(leg.foot, h);
    cleaned_hips.push_back(leg.hip);
    const std::vector<Eigen::Vector3d> now = moved ? motion::world_positions(anim) : std::vector<Eigen::Vector3d>{};
    const std::vector<Eigen::Vector3d> lock =
        contact_locks(moved ? std::span<const Eigen::Vector3d>(now) : start, J, leg.foot, segs, c.foot_height[l], up);
    // Out of reach below the hip (the stylized hips rose or tilted), the lock is lifted,
    // as a person rises onto the toes, rather than let the foot trail its hip; past the
    // lift's limit, or out of reach sideways, it trails.
    const std::vector<double> lift = st.lift_out_of_reach ? lock_lift(anim, c, l, segs, lock, chain, st, height, pos, rot)
                                                          : std::vector<double>(F, 0.0);
    for (int f = 0; f < F; ++f) {
      result.max_foot_lift = std::max(result.max_foot_lift, lift[f]);
      const auto [w, seg] = lock_weight(segs, f, st.blend_frames);
      if (seg < 0) continue;
      motion::chain_transforms(anim, f, chain, pos, rot);
      const Eigen::Vector3d A = pos[leg.foot];
      const Eigen::Vector3d T = A + w * (lock[seg] + lift[f] * Eigen::Vector3d::Unit(up) - A);
      const LegRotations r = two_bone_ik(pos[leg.hip], pos[leg.knee], A, T, rot[leg.hip], rot[leg.knee], st.soft_reach);
      if (!r.solved) continue;
      const int hp = sk.parent(leg.hip);
      const Eigen::Matrix3d Rparent = hp >= 0 ? rot[hp] : Eigen::Matrix3d::Identity();
      set_local_rotation(anim, leg.hip, f, Rparent.transpose() * r.hip);
      set_local_rotation(anim, leg.knee, f, r.hip.transpose() * r.knee);
      set_local_rotation(anim, leg.foot, f, r.knee.transpose() * rot[leg.foot]);  // foot keeps its world orientation
    }
  }
  if (result.max_foot_lift > 0) result.max_foot_lift /= height;
  return result;
}

}  // namespace stylefill::transfer
