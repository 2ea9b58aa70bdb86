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

}  // namespace stylefill::eval
