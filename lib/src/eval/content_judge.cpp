#include "stylefill/eval/content_judge.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace stylefill::eval {

ContentJudge ContentJudge::train(const std::vector<Eigen::VectorXd>& neutral, const std::vector<std::string>& neutral_actions,
                                 const std::vector<Eigen::VectorXd>& styled, const std::vector<std::string>& styled_actions) {
  assert(!neutral.empty() && neutral.size() == neutral_actions.size() && styled.size() == styled_actions.size());
  ContentJudge j;
  std::map<std::string, int> count;
  for (std::size_t i = 0; i < neutral.size(); ++i) {
    auto& p = j.prototype_[neutral_actions[i]];
    p = count[neutral_actions[i]]++ ? Eigen::VectorXd(p + neutral[i]) : neutral[i];
  }
  for (auto& [a, p] : j.prototype_) p /= count[a];
  const Eigen::Index d = neutral.front().size();
  Eigen::VectorXd var = Eigen::VectorXd::Zero(d);
  int n = 0;
  for (std::size_t i = 0; i < styled.size(); ++i) {
    const auto it = j.prototype_.find(styled_actions[i]);
    if (it == j.prototype_.end()) continue;
    var += (styled[i] - it->second).cwiseAbs2();
    ++n;
  }
  if (n > 0) var /= n;
  // Floored at 5% of the median spread, as the style judges' standardisation is.
  std::vector<double> sd(var.data(), var.data() + d);
  for (double& v : sd) v = std::sqrt(v);
  std::sort(sd.begin(), sd.end());
  const double floor = std::max(1e-12, 0.05 * sd[sd.size() / 2]);
  j.inv_scale_.resize(d);
  for (Eigen::Index k = 0; k < d; ++k) j.inv_scale_[k] = 1.0 / std::max(std::sqrt(var[k]), floor);
  return j;
}

std::string ContentJudge::action(const Eigen::VectorXd& x) const {
  std::string best;
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& [a, p] : prototype_) {
    const double d = (x - p).cwiseProduct(inv_scale_).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = a;
    }
  }
  return best;
}

}  // namespace stylefill::eval
