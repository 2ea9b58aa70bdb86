#include "stylefill/motion/posture.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "stylefill/motion/body_parts.hpp"
#include "stylefill/motion/fk.hpp"

namespace stylefill::motion {

namespace {

// The limb chain from its first joint down through single children.
std::vector<int> chain_from(int first, const std::vector<std::vector<int>>& kids) {
  std::vector<int> c{first};
  while (kids[c.back()].size() == 1) c.push_back(kids[c.back()].front());
  return c;
}

// (a, b, c) around the two longest consecutive bones of a chain.
std::optional<std::array<int, 3>> limb_joints(const Skeleton& sk, const std::vector<int>& chain) {
  if (chain.size() < 3) return std::nullopt;
  std::size_t best = 0;
  double best_len = -1;
  for (std::size_t i = 0; i + 2 < chain.size(); ++i) {
    const double len = sk.joint(chain[i + 1]).offset.norm() + sk.joint(chain[i + 2]).offset.norm();
    if (len > best_len) {
      best_len = len;
      best = i;
    }
  }
  return std::array<int, 3>{chain[best], chain[best + 1], chain[best + 2]};
}

}  // namespace

std::optional<PostureRig> posture_rig(const Animation& anim, int up) {
  const Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count();
  if (anim.frame_count < 1) return std::nullopt;
  const std::vector<int> part = body_parts(sk);
  std::vector<std::vector<int>> kids(static_cast<std::size_t>(J));
  for (int j = 1; j < J; ++j) kids[sk.parent(j)].push_back(j);
  // The limbs of each part: chains starting at a joint whose parent is outside the part.
  std::map<int, std::vector<std::vector<int>>> limbs;
  for (int j = 1; j < J; ++j)
    if (part[j] != 0 && part[sk.parent(j)] != part[j]) limbs[part[j]].push_back(chain_from(j, kids));
  // Where the limbs are at the first frame (offsets alone are in bone frames, not world).
  std::vector<Eigen::Vector3d> rest(static_cast<std::size_t>(J));
  FkJob{&anim, 0, 1, rest, {}}.run();
  std::vector<int> pairs, singles;
  for (const auto& [p, chains] : limbs) (chains.size() == 2 ? pairs : singles).push_back(p);
  if (pairs.size() != 2 || singles.empty()) return std::nullopt;
  auto low = [&](int p) {
    double h = 0;
    for (const auto& c : limbs[p]) h += rest[c.back()][up];
    return h;
  };
  if (low(pairs[0]) > low(pairs[1])) std::swap(pairs[0], pairs[1]);  // legs first
  PostureRig rig;
  for (int side = 0; side < 2; ++side) {
    const auto leg = limb_joints(sk, limbs[pairs[0]][side]);
    const auto arm = limb_joints(sk, limbs[pairs[1]][side]);
    if (!leg || !arm) return std::nullopt;
    rig.legs[side] = *leg;
    rig.arms[side] = *arm;
  }
  rig.pelvis = sk.parent(limbs[pairs[0]][0].front());
  rig.trunk_top = sk.parent(limbs[pairs[1]][0].front());
  // The head: the highest single chain.
  int head = singles.front();
  for (int p : singles)
    if (rest[limbs[p][0].back()][up] > rest[limbs[head][0].back()][up]) head = p;
  rig.head_base = limbs[head][0].front();
  rig.head_end = limbs[head][0].back();
  if (rig.pelvis < 0 || rig.trunk_top < 0 || rig.head_base == rig.head_end) return std::nullopt;
  return rig;
}

Eigen::VectorXd posture_descriptors(const Animation& anim, const PostureRig& rig, int up, int stride) {
  const int J = anim.skeleton->joint_count();
  const double H = std::max(1e-9, skeleton_height(anim));
  stride = std::max(1, stride);
  std::vector<Eigen::Vector3d> pos(static_cast<std::size_t>(J));
  Eigen::Vector3d U = Eigen::Vector3d::Zero();
  U[up] = 1;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(kPostureDescriptors);
  int n = 0;
  auto cos_at = [&](const std::array<int, 3>& l) {
    return (pos[l[0]] - pos[l[1]]).normalized().dot((pos[l[2]] - pos[l[1]]).normalized());
  };
  for (int f = 0; f < anim.frame_count; f += stride) {
    FkJob{&anim, f, 1, pos, {}}.run();
    Eigen::Vector3d L = pos[rig.legs[1][0]] - pos[rig.legs[0][0]];
    L -= L.dot(U) * U;
    if (L.norm() < 1e-12) continue;
    L.normalize();
    const Eigen::Vector3d F = U.cross(L);
    const Eigen::Vector3d& pelvis = pos[rig.pelvis];
    const Eigen::Vector3d trunk = (pos[rig.trunk_top] - pelvis).normalized();
    const Eigen::Vector3d head = (pos[rig.head_end] - pos[rig.head_base]).normalized();
    Eigen::VectorXd d(kPostureDescriptors);
    d[0] = trunk.dot(F);
    d[1] = trunk.dot(U);
    d[2] = head.dot(F);
    d[3] = head.dot(U);
    d[4] = d[5] = d[6] = d[7] = d[8] = d[9] = 0;
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d hand = pos[rig.arms[s][2]] - pos[rig.trunk_top];
      d[4] += cos_at(rig.arms[s]) / 2;
      d[5] += (pos[rig.arms[s][2]] - pelvis).dot(U) / H / 2;
      d[6] += hand.dot(F) / H / 2;
      d[7] += std::abs(hand.dot(L)) / H / 2;
      d[8] += cos_at(rig.legs[s]) / 2;
      d[9] += (pos[rig.legs[s][2]] - pelvis).dot(F) / H / 2;
    }
    d[10] = std::abs((pos[rig.legs[1][2]] - pos[rig.legs[0][2]]).dot(L)) / H;
    d[11] = pelvis.dot(U) / H;
    d[12] = (pos[rig.head_end] - pelvis).dot(U) / H;
    sum += d;
    ++n;
  }
  return n > 0 ? Eigen::VectorXd(sum / n) : sum;
}

}  // namespace stylefill::motion
