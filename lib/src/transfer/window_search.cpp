#include "stylefill/transfer/window_search.hpp"

#include <algorithm>
#include <cassert>

namespace stylefill::transfer {

namespace {

bool nearer(const Neighbour& a, const Neighbour& b) {
  return a.distance2 < b.distance2 || (a.distance2 == b.distance2 && a.window < b.window);
}

}  // namespace

void WindowSearch::block(const ScaleIndex& sc, const FeatureRows& queries, int q0, int rows) {
  const Eigen::Index W = sc.features.rows();
  norms_ = sc.features.rowwise().squaredNorm();  // W·D per block of 64 queries: cheap, and never stale
  cross_.resize(rows, W);
  cross_.noalias() = queries.middleRows(q0, rows) * sc.features.transpose();
  dist_.resize(static_cast<std::size_t>(rows) * W);
  for (int r = 0; r < rows; ++r) {
    const double qn = queries.row(q0 + r).squaredNorm();
    double* d = dist_.data() + static_cast<std::size_t>(r) * W;
    for (Eigen::Index w = 0; w < W; ++w) d[w] = std::max(0.0, qn + norms_[w] - 2.0 * cross_(r, w));
  }
}

int WindowSearch::nearest_columns(const ScaleIndex& sc, int k) {
  return std::max(1, std::min(k, static_cast<int>(sc.features.rows())));
}

void WindowSearch::nearest(const ScaleIndex& sc, const FeatureRows& queries, int k, std::vector<Neighbour>& out) {
  const int Q = static_cast<int>(queries.rows());
  out.resize(static_cast<std::size_t>(Q) * nearest_columns(sc, k));
  nearest_rows(sc, queries, k, 0, Q, out);
}

template <class PerRow>
void WindowSearch::for_rows(const ScaleIndex& sc, const FeatureRows& queries, int q0, int rows, PerRow per_row) {
  const std::size_t W = static_cast<std::size_t>(sc.features.rows());
  for (int b0 = q0; b0 < q0 + rows; b0 += kQueryBlock) {
    const int n = std::min(kQueryBlock, q0 + rows - b0);
    block(sc, queries, b0, n);
    for (int r = 0; r < n; ++r) per_row(b0 + r, dist_.data() + static_cast<std::size_t>(r) * W);
  }
}

void WindowSearch::nearest_rows(const ScaleIndex& sc, const FeatureRows& queries, int k, int q0, int rows,
                                std::vector<Neighbour>& out) {
  const int W = static_cast<int>(sc.features.rows());
  k = nearest_columns(sc, k);
  assert(out.size() >= static_cast<std::size_t>(q0 + rows) * k);
  idx_.resize(W);
  for_rows(sc, queries, q0, rows, [&](int q, const double* dist) {
    Neighbour* o = out.data() + static_cast<std::size_t>(q) * k;
    auto closer = [&](int a, int b) { return dist[a] < dist[b] || (dist[a] == dist[b] && a < b); };
    if (k == 1) {
      int best = 0;
      for (int w = 1; w < W; ++w)
        if (closer(w, best)) best = w;
      o[0] = {best, dist[best]};
      return;
    }
    for (int w = 0; w < W; ++w) idx_[w] = w;
    std::nth_element(idx_.begin(), idx_.begin() + (k - 1), idx_.end(), closer);
    std::sort(idx_.begin(), idx_.begin() + k, closer);
    for (int i = 0; i < k; ++i) o[i] = {idx_[i], dist[idx_[i]]};
  });
}

int WindowSearch::pair_columns(const ScaleIndex& sc) {
  // Column of each pair in a row, or -1 for a pair without windows at this scale.
  const int W = static_cast<int>(sc.features.rows());
  int pairs = 0;
  for (int w = 0; w < W; ++w) pairs = std::max(pairs, sc.owner[w].first + 1);
  column_.assign(pairs, -1);
  int K = 0;
  for (int w = 0; w < W; ++w)
    if (column_[sc.owner[w].first] < 0) column_[sc.owner[w].first] = K++;
  return K;
}

void WindowSearch::nearest_per_pair(const ScaleIndex& sc, const FeatureRows& queries, std::vector<Neighbour>& out) {
  const int Q = static_cast<int>(queries.rows());
  out.resize(static_cast<std::size_t>(Q) * pair_columns(sc));
  nearest_per_pair_rows(sc, queries, 0, Q, out);
}

void WindowSearch::nearest_per_pair_rows(const ScaleIndex& sc, const FeatureRows& queries, int q0, int rows,
                                         std::vector<Neighbour>& out) {
  const int W = static_cast<int>(sc.features.rows());
  const int K = pair_columns(sc);
  assert(out.size() >= static_cast<std::size_t>(q0 + rows) * K);
  for_rows(sc, queries, q0, rows, [&](int q, const double* dist) {
    Neighbour* row = out.data() + static_cast<std::size_t>(q) * K;
    std::fill(row, row + K, Neighbour{});
    for (int w = 0; w < W; ++w) {
      Neighbour& best = row[column_[sc.owner[w].first]];
      if (best.window < 0 || dist[w] < best.distance2) best = {w, dist[w]};  // w ascends: ties keep the lower index
    }
    std::sort(row, row + K, nearer);
  });
}

}  // namespace stylefill::transfer
