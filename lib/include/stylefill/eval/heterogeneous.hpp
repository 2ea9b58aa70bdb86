#pragma once
// The heterogeneous benchmark (issue: windowed and generalized worth their cost): the
// case the sliding-window transfer exists for, a clip whose content changes. Each item
// joins two neutral clips of different families (motion/splice.hpp, a short crossfade;
// each cell's longest take, so the segments are as long as the data allows),
// say walk → bow, and stylizes the joined clip as one target. The hidden truth is the
// same two actions captured in the target style, joined the same way. Each segment
// (the frames before the overlap, the frames after it) is scored on its own, against
// its own action: core applies one whole-clip change and cannot fit both, windowed
// chooses per frame.
//
// Honest as the family protocol (eval/protocol.hpp): an item hides every styled clip of
// both actions' families from the synthesis, the rotation reference and the judges.
// Pairs come from a rule on names (both actions evaluable, families different, both in
// the same dev/test split, first < second by name), never from scores.

#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/eval/loo.hpp"
#include "stylefill/eval/protocol.hpp"

namespace stylefill::eval {

// The name suffix of HeterogeneousOptions::segment_reference's items.
inline constexpr const char* kApartSuffix = " (each action apart)";

struct HeterogeneousOptions {
  std::vector<std::pair<std::string, std::string>> pairs;  // (first, second) actions; empty: the rule above
  std::vector<MethodSpec> methods;                         // identity is an ordinary method
  std::vector<std::string> styles;                         // empty: every style both actions have
  std::string families;                                    // make_families spec; empty: the default rule
  // Overlap of the two clips. Short: Bandai-1's neutral dash and run are 20 and 24
  // frames, and the overlap belongs to neither segment.
  double crossfade_seconds = 0.2;
  // Also score, per method, the two neutral clips stylized apart and then joined (named
  // METHOD + kApartSuffix): a reference that is told where the join is, not a method.
  // It says how much a method that could fit each segment separately would gain.
  bool segment_reference = false;
  int threads = 0;                                         // pairs in parallel; 0: all cores
};

// One segment of one (pair, style, method): each judge's verdict, and the distance
// ratio d(output, truth) / d(neutral input, truth) in the headline judge's space.
struct SegmentResult {
  std::map<std::string, Verdict> verdict;  // judge -> verdict on the output
  double distance_ratio = 0;
};

struct HeterogeneousItem {
  std::string first, second, style, method;
  Split split = Split::dev;
  std::array<int, 2> frames{};           // scored frames per segment
  std::array<SegmentResult, 2> segment;  // 0: first action, 1: second
  double jerk = 0, jerk_truth = 0;       // heights/s³ over the whole joined clip
  double skate_out = 0;                  // planted-foot speed on the clip's own contacts, heights/s
  std::string output_digest;             // SHA-256 of the output's channel values (leakage test)
};

// The truth's own verdicts per (pair, style, segment): the ceiling.
struct HeterogeneousTruth {
  std::string first, second, style;
  Split split = Split::dev;
  std::array<std::map<std::string, Verdict>, 2> verdict;
};

struct HeterogeneousReport {
  std::string neutral;
  Families families;
  std::map<std::string, Split> split;
  std::vector<std::pair<std::string, std::string>> pairs;
  std::vector<HeterogeneousItem> items;
  std::vector<HeterogeneousTruth> truths;
  nlohmann::json config;
  double seconds = 0;
};

// The pairs of the rule above for a loaded corpus's evaluable cells.
std::vector<std::pair<std::string, std::string>> heterogeneous_pairs(
    const std::vector<std::pair<std::string, std::string>>& evaluable, const Families& families,
    const std::map<std::string, Split>& split);

Result<HeterogeneousReport> run_heterogeneous(const corpus::Corpus& corpus, const HeterogeneousOptions& options);

// DIR/heterogeneous.json and DIR/heterogeneous.md (per method and split: recognition of
// each segment and of both, per judge; distance ratios; jerk; cells won and lost
// against core), written atomically.
nlohmann::json to_json(const HeterogeneousReport& report);
std::string to_markdown(const HeterogeneousReport& report);
Status write_heterogeneous_report(const HeterogeneousReport& report, const std::string& dir);

}  // namespace stylefill::eval
