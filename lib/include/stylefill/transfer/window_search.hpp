#pragma once
// Exact nearest-window search for the windowed methods. Squared distances are
// |q|² + |f|² − 2·q·f with the products of a block of query rows against every window
// taken as one matrix product (Eigen runs it single-threaded: EIGEN_DONT_PARALLELIZE),
// in blocks of kQueryBlock rows from the first, so the scratch stays small and the
// bits never depend on threads. Triangle-inequality pruning was measured against this
// and lost: at 1,253 Bandai windows it still measured 20-60% of them, one at a time,
// slower than the blocked product of all.

#include <vector>

#include <Eigen/Core>

#include "stylefill/transfer/style_db.hpp"

namespace stylefill::transfer {

// Caller-owned scratch (one per thread); grows on demand and is reused across clips.
class WindowSearch {
 public:
  static constexpr int kQueryBlock = 64;
  // The k nearest windows of `sc` to every query row, nearest first, ties by window
  // index: out is [query][k] (k capped at the window count).
  void nearest(const ScaleIndex& sc, const FeatureRows& queries, int k, std::vector<Neighbour>& out);
  // Each pair's nearest window to every query row: out is [query][pair with windows at
  // this scale], each row sorted nearest first with ties by window index; the first of a
  // row is nearest(…, 1)'s (same distances, bit for bit).
  void nearest_per_pair(const ScaleIndex& sc, const FeatureRows& queries, std::vector<Neighbour>& out);

  // The same for query rows [q0, q0 + rows) only, into rows of `out`, which must hold
  // (q0 + rows)·columns entries: a caller that has only the first rows of its queries
  // yet. The bits are the whole call's when q0 is a multiple of kQueryBlock and rows is
  // too or reaches the last query (the blocks then have the same shapes).
  // nearest_columns / pair_columns give the row width.
  static int nearest_columns(const ScaleIndex& sc, int k);
  int pair_columns(const ScaleIndex& sc);
  void nearest_rows(const ScaleIndex& sc, const FeatureRows& queries, int k, int q0, int rows, std::vector<Neighbour>& out);
  void nearest_per_pair_rows(const ScaleIndex& sc, const FeatureRows& queries, int q0, int rows,
                             std::vector<Neighbour>& out);

 private:
  // Squared distances of query rows [q0, q0 + rows) to every window, into dist_ [row][window].
  void block(const ScaleIndex& sc, const FeatureRows& queries, int q0, int rows);
  // per_row(query, its distances to every window) for rows [q0, q0 + rows), block by block.
  template <class PerRow>
  void for_rows(const ScaleIndex& sc, const FeatureRows& queries, int q0, int rows, PerRow per_row);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> cross_;
  Eigen::VectorXd norms_;  // |f|² per window
  std::vector<double> dist_;
  std::vector<int> idx_, column_;
};

}  // namespace stylefill::transfer
