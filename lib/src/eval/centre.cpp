#include "stylefill/eval/centre.hpp"

#include <cassert>
#include <map>

namespace stylefill::eval {

Eigen::VectorXd action_centre(std::span<const Eigen::VectorXd> x, std::span<const std::string> styles) {
  assert(!x.empty() && x.size() == styles.size());
  std::map<std::string, std::pair<Eigen::VectorXd, int>> per;
  for (std::size_t i = 0; i < x.size(); ++i) {
    auto& [sum, n] = per[styles[i]];
    if (n++ == 0) sum = x[i];
    else sum += x[i];
  }
  Eigen::VectorXd c = Eigen::VectorXd::Zero(x.front().size());
  for (const auto& [style, p] : per) c += p.first / p.second;
  return c / static_cast<double>(per.size());
}

void CentredRows::add(std::span<const Eigen::VectorXd> clips, std::span<const std::string> clip_styles,
                      const std::string& group) {
  const Eigen::VectorXd c = action_centre(clips, clip_styles);
  for (std::size_t i = 0; i < clips.size(); ++i) {
    x.push_back(clips[i] - c);
    styles.push_back(clip_styles[i]);
    groups.push_back(group);
  }
}

}  // namespace stylefill::eval
