#pragma once
// The core blend (blend_pairs) grouped by neutral clip. A pair's weight is its neutral
// clip's: the distance to the target is that clip's skeletal-power distance. So the
// blend over a database's pairs (T² per action with T takes per cell) needs, per
// neutral clip, only sums over its pairs that do not depend on the target. They are
// made once per database (PairGroups), and a target's blend then costs
// O(clips × DOFs) instead of O(pairs × DOFs): 13,689 pairs but 702 clips per style at
// 39 takes per cell. Equal to blend_pairs up to rounding (a test holds it to 1e-12).

#include <array>
#include <functional>
#include <span>
#include <vector>

#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

// A database's pairs grouped by their neutral clip, with the pair sums the blend reads.
// [group][dof] arrays are row-major.
struct PairGroups {
  int dofs = 0;
  std::vector<int> neutral;        // [group]: its neutral clip, an index into the clips
  std::vector<int> group_of_pair;  // [pair]
  std::vector<int> pairs_in;       // [group]: how many pairs share its distance
  // [group][dof], over the group's pairs that have the DOF: how many, Σ log ratio, and
  // Σ Δμ/|Δμ| (pairs whose posture moves).
  std::vector<double> count, log_ratio, dir;
  // [group], over the group's pairs with |Δμ| > 0: Σ |Δμ|, and how many.
  std::vector<double> length, length_count;
  std::vector<char> present;  // [dof]: some pair has it
  // The styled clips, and for each the set of groups it is paired with (an index into
  // `sets`; the styled clips of one action share one set).
  std::vector<int> styled, set_of_styled;
  std::vector<std::vector<int>> sets;
};

// Groups `pairs` ((styled, neutral) indices into `clips`) by neutral clip and sums
// their `posture` (pair_delta with with_dR false, one per pair, on the target's DOFs).
PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       std::span<const StyleDelta> posture);

// The same sums with each pair's posture made on demand (posture(p, scratch), into
// `scratch` or found elsewhere) and dropped once summed: the T² postures per action are
// never held. Groups are summed in parallel (`posture` must be thread safe), each over
// its pairs in pair order, so the bits are the span form's.
using PostureOf = std::function<const StyleDelta&(std::size_t pair, StyleDelta& scratch)>;
PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       const PostureOf& posture);

// blend_weights of the pairs' distances, computed per group: `distance` and
// `multiplicity` per group (each of a group's pairs has its distance), `weights` per
// group. Every pair's weight is its group's, with the bits blend_weights gives it.
void group_weights(std::span<const double> distance, std::span<const int> multiplicity, double width,
                   std::span<double> weights);

// blend_pairs over the grouped pairs: `weights` has one weight per group (group_weights).
StyleDelta blend_groups(std::span<const ClipSpectrum* const> clips, const PairGroups& groups,
                        std::span<const double> weights, const motion::Motion& target);

}  // namespace stylefill::transfer
