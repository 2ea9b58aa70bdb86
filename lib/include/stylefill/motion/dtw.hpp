#pragma once
// Dynamic time warping between two sequences of feature vectors (frame-major,
// `dims` values per frame), Euclidean frame distance, steps (1,0), (0,1), (1,1).
// Memory and time are O(n·m); callers keep clips to a few thousand frames.

#include <span>
#include <vector>

namespace stylefill::motion {

struct DtwResult {
  double cost = 0;                      // sum of frame distances along the path
  std::vector<std::pair<int, int>> path;  // (i, j) from (0, 0) to (n − 1, m − 1)
  // For every frame i of the first sequence, the mean of the j matched to it (rounded).
  std::vector<int> match;
};

DtwResult dtw(std::span<const double> a, int n, std::span<const double> b, int m, int dims);

}  // namespace stylefill::motion
