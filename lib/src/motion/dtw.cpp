#include "stylefill/motion/dtw.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace stylefill::motion {

DtwResult dtw(std::span<const double> a, int n, std::span<const double> b, int m, int dims) {
  assert(n >= 1 && m >= 1);
  assert(a.size() >= static_cast<std::size_t>(n) * dims && b.size() >= static_cast<std::size_t>(m) * dims);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> acc(static_cast<std::size_t>(n) * m, inf);
  auto at = [&](int i, int j) -> double& { return acc[static_cast<std::size_t>(i) * m + j]; };
  auto dist = [&](int i, int j) {
    double s = 0;
    for (int k = 0; k < dims; ++k) {
      const double d = a[static_cast<std::size_t>(i) * dims + k] - b[static_cast<std::size_t>(j) * dims + k];
      s += d * d;
    }
    return std::sqrt(s);
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double c = dist(i, j);
      double best = (i == 0 && j == 0) ? 0.0 : inf;
      if (i > 0 && j > 0) best = std::min(best, at(i - 1, j - 1));
      if (i > 0) best = std::min(best, at(i - 1, j));
      if (j > 0) best = std::min(best, at(i, j - 1));
      at(i, j) = best + c;
    }
  DtwResult r;
  r.cost = at(n - 1, m - 1);
  int i = n - 1, j = m - 1;
  r.path.push_back({i, j});
  while (i > 0 || j > 0) {
    // Ties prefer the diagonal, then i − 1: deterministic.
    if (i > 0 && j > 0 && at(i - 1, j - 1) <= at(i - 1, j) && at(i - 1, j - 1) <= at(i, j - 1)) {
      --i;
      --j;
    } else if (i > 0 && (j == 0 || at(i - 1, j) <= at(i, j - 1))) {
      --i;
    } else {
      --j;
    }
    r.path.push_back({i, j});
  }
  std::reverse(r.path.begin(), r.path.end());
  std::vector<double> sum(n, 0.0);
  std::vector<int> count(n, 0);
  for (auto [pi, pj] : r.path) {
    sum[pi] += pj;
    ++count[pi];
  }
  r.match.resize(n);
  for (int k = 0; k < n; ++k) r.match[k] = static_cast<int>(std::lround(sum[k] / count[k]));
  return r;
}

}  // namespace stylefill::motion
