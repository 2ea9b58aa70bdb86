#include "stylefill/transfer/foot_plants.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>

#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/fk.hpp"

namespace stylefill::transfer {

using motion::Animation;
using motion::Skeleton;

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The Euler order of a joint with exactly three distinct rotation channels, with the
// channel indices; false otherwise.
bool euler_channels(const Skeleton& sk, int j, motion::EulerOrder& order, std::array<int, 3>& chan) {
  int n = 0;
  const auto chans = sk.channels(j);
  for (std::size_t k = 0; k < chans.size(); ++k)
    if (bvh::is_rotation(chans[k])) {
      if (n == 3) return false;
      order[n] = bvh::channel_axis(chans[k]);
      chan[n] = sk.channel_begin(j) + static_cast<int>(k);
      ++n;
    }
  return n == 3 && order[0] != order[1] && order[1] != order[2] && order[0] != order[2];
}

void set_local_rotation(Animation& a, int j, int f, const Eigen::Matrix3d& R) {
  motion::EulerOrder order;
  std::array<int, 3> chan;
  if (!euler_channels(*a.skeleton, j, order, chan)) return;
  const Eigen::Vector3d near(a.at(chan[0], f), a.at(chan[1], f), a.at(chan[2], f));
  const Eigen::Vector3d e = motion::matrix_to_euler(order, R, near);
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

int remove_foot_sliding(Animation& anim, const Contacts& c, const FootSettings& st,
                        std::span<const Eigen::Vector3d> positions) {
  const Skeleton& sk = *anim.skeleton;
  const int F = anim.frame_count, J = sk.joint_count(), up = st.up_axis;
  int skipped = 0;
  std::vector<Eigen::Vector3d> pos(J);
  std::vector<Eigen::Matrix3d> rot(J);
  // World positions before any leg is cleaned; a leg's foot keeps them while no earlier
  // cleaned leg's hip is its ancestor (legs are disjoint chains in a humanoid).
  std::vector<Eigen::Vector3d> initial;
  if (positions.empty()) initial = motion::world_positions(anim);
  const std::span<const Eigen::Vector3d> start = positions.empty() ? std::span<const Eigen::Vector3d>(initial) : positions;
  assert(start.size() == static_cast<std::size_t>(F) * J);
  std::vector<int> cleaned_hips;
  auto below = [&](int joint, int ancestor) {
    for (int j = joint; j >= 0; j = sk.parent(j))
      if (j == ancestor) return true;
    return false;
  };
  for (std::size_t l = 0; l < c.legs.size(); ++l) {
    const Leg& leg = c.legs[l];
    motion::EulerOrder o;
    std::array<int, 3> ch;
    if (!euler_channels(sk, leg.hip, o, ch) || !euler_channels(sk, leg.knee, o, ch) ||
        !euler_channels(sk, leg.foot, o, ch)) {
      ++skipped;
      continue;
    }
    const std::vector<int> chain = motion::ancestor_chain(sk, leg.foot);  // hip and knee are on it
    const auto segs = segments(c.planted[l]);
    if (segs.empty()) continue;
    // Lock positions: the stylized foot's mean over the contact, at the input's height.
    bool moved = false;
    for (int h : cleaned_hips) moved |= below(leg.foot, h);
    std::vector<Eigen::Vector3d> recomputed;
    if (moved) recomputed = motion::world_positions(anim);
    const std::span<const Eigen::Vector3d> before = moved ? std::span<const Eigen::Vector3d>(recomputed) : start;
    cleaned_hips.push_back(leg.hip);
    std::vector<Eigen::Vector3d> lock;
    for (auto [s, e] : segs) {
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      double h = 0;
      for (int f = s; f <= e; ++f) {
        m += before[static_cast<std::size_t>(f) * J + leg.foot];
        h += c.foot_height[l][f];
      }
      m /= (e - s + 1);
      m[up] = h / (e - s + 1);
      lock.push_back(m);
    }
    for (int f = 0; f < F; ++f) {
      // Weight 1 inside a contact, ramping to 0 over blend_frames outside it.
      double w = 0;
      int seg = -1;
      for (std::size_t k = 0; k < segs.size(); ++k) {
        const int dist = f < segs[k].first ? segs[k].first - f : f > segs[k].second ? f - segs[k].second : 0;
        const double wk = dist == 0 ? 1.0 : dist <= st.blend_frames ? 1.0 - double(dist) / (st.blend_frames + 1) : 0.0;
        if (wk > w) {
          w = wk;
          seg = static_cast<int>(k);
        }
      }
      if (seg < 0) continue;
      motion::chain_transforms(anim, f, chain, pos, rot);
      const Eigen::Vector3d H = pos[leg.hip], K = pos[leg.knee], A = pos[leg.foot];
      const Eigen::Vector3d T = A + w * (lock[seg] - A);
      const double l1 = (K - H).norm(), l2 = (A - K).norm();
      if (l1 < 1e-9 || l2 < 1e-9) continue;
      const double d = std::clamp((T - H).norm(), std::abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6);
      // Knee: rotate the shin in the leg's plane to get hip–ankle distance d.
      const Eigen::Vector3d u = H - K, v = A - K;
      Eigen::Vector3d n = u.cross(v);
      if (n.norm() < 1e-9 * l1 * l2) n = rot[leg.hip] * Eigen::Vector3d::UnitX();  // straight leg
      n.normalize();
      const double cur = std::acos(std::clamp(u.dot(v) / (l1 * l2), -1.0, 1.0));
      const double want = std::acos(std::clamp((l1 * l1 + l2 * l2 - d * d) / (2 * l1 * l2), -1.0, 1.0));
      const Eigen::Matrix3d dK = Eigen::AngleAxisd(want - cur, n).toRotationMatrix();
      const Eigen::Vector3d A1 = K + dK * v;
      // Hip: swing the whole leg so the ankle points at the target.
      const Eigen::Matrix3d dH = Eigen::Quaterniond::FromTwoVectors(A1 - H, T - H).toRotationMatrix();
      const Eigen::Matrix3d Rh = dH * rot[leg.hip];
      const Eigen::Matrix3d Rk = dH * dK * rot[leg.knee];
      const int hp = sk.parent(leg.hip);
      const Eigen::Matrix3d Rparent = hp >= 0 ? rot[hp] : Eigen::Matrix3d::Identity();
      set_local_rotation(anim, leg.hip, f, Rparent.transpose() * Rh);
      set_local_rotation(anim, leg.knee, f, Rh.transpose() * Rk);
      set_local_rotation(anim, leg.foot, f, Rk.transpose() * rot[leg.foot]);  // foot keeps its world orientation
    }
  }
  return skipped;
}

}  // namespace stylefill::transfer
