#pragma once
// The core blend (blend_pairs) grouped by neutral clip. A pair's weight is its neutral
// clip's: the distance to the target is that clip's skeletal-power distance. So the
// blend over a database's pairs (T² per action with T takes per cell) needs, per
// neutral clip, only sums over its pairs that do not depend on the target. They are
// made once per database (PairGroups), and a target's blend then costs
// O(clips × DOFs) instead of O(pairs × DOFs): 13,689 pairs but 702 clips per style at
// 39 takes per cell. ΔR is linear in the clips' amplitudes: the styled side is summed
// per set and target length (StyledSums), neutral clips of one length are summed before
// one resampling, and several targets share one pass over the clips. Equal to
// blend_pairs up to rounding (a test holds it to 1e-12).

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <span>
#include <vector>

#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

struct PairGroups;

// Per target length n: each set's styled amplitudes, resampled onto n's bins and summed
// ([set][dof][bin]; a DOF a clip lacks adds nothing). In the blend every styled clip of
// a set has the same coefficient per DOF, so its styled side is these sums, made once
// per length instead of once per target. A length is kept from its first request when
// the sets hold kKeepAtOnce styled clips each on average (a sum then saves that many
// resamplings), else from its second (a corpus of a few takes per cell, whose targets
// all differ in length, keeps none). Thread safe. Bounded: past kMaxBytes it starts
// again, and a sum is the same bits whenever it is made.
class StyledSums {
 public:
  static constexpr std::size_t kMaxBytes = std::size_t{64} << 20;
  static constexpr std::size_t kKeepAtOnce = 4;
  StyledSums() = default;
  // A copy starts empty: the sums are of the groups that hold them.
  StyledSums(const StyledSums&) {}
  StyledSums& operator=(const StyledSums&) { return *this; }
  // The sums for `n`-frame targets, of `groups` over `clips` (those group_pairs read;
  // every call passes the same). The bound is per groups: the database's, each view's.
  std::shared_ptr<const std::vector<double>> at(std::span<const ClipSpectrum* const> clips, const PairGroups& groups,
                                                int n);

 private:
  struct Entry {
    std::once_flag made;  // the first reader makes the sums, the others wait for them
    std::vector<double> sums;
  };
  std::mutex mutex_;
  std::map<int, std::shared_ptr<Entry>> by_length_;
  std::set<int> seen_;  // lengths asked for
  std::size_t bytes_ = 0;
  const ClipSpectrum* first_clip_ = nullptr;  // of the first call's clips (checked by assert)
};

// A database's pairs grouped by their neutral clip, with the pair sums the blend reads.
// [group][dof] arrays are row-major.
struct PairGroups {
  int dofs = 0;
  std::vector<int> neutral;        // [group]: its neutral clip, an index into the clips
  std::vector<int> group_of_pair;  // [pair]
  std::vector<int> pairs_in;       // [group]: how many pairs share its distance
  // [group][dof], over the group's pairs that have the DOF: how many, Σ log ratio, and
  // Σ Δμ/|Δμ| (pairs whose posture moves). log_ratio only with `ratios` (else empty,
  // and the blend's ratios are 1): Eq. 5 as printed (AcPolicy::eq5) reads none.
  std::vector<double> count, log_ratio, dir;
  bool ratios = true;
  // [group], over the group's pairs with |Δμ| > 0: Σ |Δμ|, and how many.
  std::vector<double> length, length_count;
  std::vector<char> present;  // [dof]: some pair has it
  // The styled clips, and for each the set of groups it is paired with (an index into
  // `sets`; the styled clips of one action share one set).
  std::vector<int> styled, set_of_styled;
  std::vector<std::vector<int>> sets;
  // The blend resamples once per clip length, not per clip (blend_groups): the groups
  // by their neutral clip's length (stable), starting at length_starts (one past the
  // last at the end), and each set's styled clips (indices into the clips) by length.
  std::vector<int> by_length, length_starts;
  std::vector<std::vector<int>> set_styled;
  // The styled side of the blend per target length, made when first read.
  mutable StyledSums styled_sums;
};

// Groups `pairs` ((styled, neutral) indices into `clips`) by neutral clip and sums
// their `posture` (pair_delta with with_dR false, one per pair, on the target's DOFs);
// their amplitude ratios only with `ratios` (a log per pair and DOF).
PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       std::span<const StyleDelta> posture, bool ratios = true);

// The same sums with each pair's posture made on demand (posture(p, scratch), into
// `scratch` or found elsewhere) and dropped once summed: the T² postures per action are
// never held. Groups are summed in parallel (`posture` must be thread safe), each over
// its pairs in pair order, so the bits are the span form's.
using PostureOf = std::function<const StyleDelta&(std::size_t pair, StyleDelta& scratch)>;
PairGroups group_pairs(std::span<const ClipSpectrum* const> clips, std::span<const std::array<int, 2>> pairs,
                       const PostureOf& posture, bool ratios = true);

// blend_weights of the pairs' distances, computed per group: `distance` and
// `multiplicity` per group (each of a group's pairs has its distance), `weights` per
// group. Every pair's weight is its group's, with the bits blend_weights gives it.
void group_weights(std::span<const double> distance, std::span<const int> multiplicity, double width,
                   std::span<double> weights);

// Each clip's share of the blend with these group weights (TransferUsage::clip_share),
// into `share` ([clip], zeroed by the caller): a neutral clip's is its group's weight
// times its pairs, a styled clip's the weights of the groups it is paired with, both
// over the weight of all pairs. O(clips + groups), where a share per pair is O(T²).
void group_shares(const PairGroups& groups, std::span<const double> weights, std::span<double> share);

// blend_pairs over the grouped pairs: `weights` has one weight per group (group_weights).
StyleDelta blend_groups(std::span<const ClipSpectrum* const> clips, const PairGroups& groups,
                        std::span<const double> weights, const motion::Motion& target);

// The same for several targets at once (weights[t], frames[t] each; the groups' DOFs):
// every neutral clip's amplitudes are read once for all of them, where a large
// database's blend is bound by reading them, and each target gets the bits it gets alone.
std::vector<StyleDelta> blend_groups(std::span<const ClipSpectrum* const> clips, const PairGroups& groups,
                                     std::span<const std::span<const double>> weights, std::span<const int> frames);

}  // namespace stylefill::transfer
