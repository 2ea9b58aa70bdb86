#include "stylefill/motion/body_parts.hpp"

#include <map>
#include <utility>

namespace stylefill::motion {

std::vector<int> body_parts(const Skeleton& sk) {
  const int J = sk.joint_count();
  std::vector<int> children(J, 0), size(J, 1);
  std::vector<char> branches_below(J, 0);  // the subtree holds a branching joint
  for (int j = 1; j < J; ++j) ++children[sk.parent(j)];
  // Parents come before children, so one reverse pass folds subtrees upward.
  for (int j = J - 1; j >= 0; --j) {
    if (children[j] >= 2) branches_below[j] = 1;
    if (const int p = sk.parent(j); p >= 0) {
      size[p] += size[j];
      branches_below[p] |= branches_below[j];
    }
  }
  std::vector<int> part(J, 0);
  std::map<std::pair<int, int>, int> group;  // (branching parent, limb size) -> part
  for (int j = 1; j < J; ++j) {
    const int p = sk.parent(j);
    if (part[p] != 0) {
      part[j] = part[p];  // inside a limb
      continue;
    }
    if (children[p] < 2 || branches_below[j]) continue;  // trunk
    auto [it, added] = group.try_emplace({p, size[j]}, static_cast<int>(group.size()) + 1);
    part[j] = it->second;
  }
  return part;
}

}  // namespace stylefill::motion
