#pragma once
// Does the fill help the method downstream? (paper §5.1, Fig. 7.) For each fold of a
// protocol (eval/protocol.hpp; family is the real situation) three versions of the
// corpus are kept:
//   limited   every styled clip of the fold's actions removed, neutral clips kept:
//             what a user has;
//   enhanced  limited plus the fold's cells filled as `enhance` fills them (default
//             settings unless told), from the limited corpus only;
//   full      the real corpus, the ceiling; a scored clip never trains on itself
//             (leave-one-clip-out).
// Two downstream methods are trained on each version and tested on the fold's real
// styled clips:
//   classifier  the evaluation's ridge and 5-NN judges (eval/judge.hpp, each set read on
//               its own action centre, eval/centre.hpp) trained on the
//               version's styled clips: is each real clip recognized as its style?
//   transfer    a same-action example-based transfer, Eq. 5 core transfer with a
//               styled clip of the action as the source and its neutral clip as the
//               reference. enhanced: the source is a filled clip, made from another
//               neutral take than the input where the action has one (else from the
//               input itself: a copy back, flagged); limited: no clip of the action has
//               the style, so the method falls back to other actions as the fill does
//               (its output is the fill's); full: another real take of the cell (n/a
//               when the cell has one take). Scored against every real clip of the cell
//               by DTW-aligned joint error and by the limited corpus's ridge judge.

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/eval/protocol.hpp"
#include "stylefill/transfer/settings.hpp"

namespace stylefill::eval {

enum class CorpusVersion { limited = 0, enhanced = 1, full = 2 };
inline constexpr std::array<const char*, 3> kVersionNames = {"limited", "enhanced", "full"};

struct DownstreamOptions {
  Protocol protocol = Protocol::family;
  std::string families;  // make_families spec; empty: the default rule
  std::vector<std::pair<std::string, std::string>> cells;  // empty: every evaluable cell
  transfer::TransferSettings settings;  // the fill (enhanced); default: what enhance runs
  int threads = 0;                      // folds in parallel; 0: all cores
};

// What trained one version's classifier in one fold: the captured clip ids (the very
// list the judges were trained from) and how many filled clips were added.
struct TrainingSet {
  std::vector<std::int64_t> captured_ids;
  int filled = 0;
};

struct DownstreamFold {
  std::string name;
  std::vector<std::string> excluded_actions;
  std::vector<std::int64_t> library_ids;  // the fill's style library (the limited corpus)
  TrainingSet limited, enhanced;
  // full, per scored clip id: every styled captured clip but that one.
  std::map<std::int64_t, TrainingSet> full;
};

// One cell: its real clips scored under each version (index: CorpusVersion).
struct DownstreamCell {
  std::string fold, family, action, style;
  Split split = Split::dev;
  int real = 0;  // real clips scored
  std::map<std::string, std::array<int, 3>> classifier_hits;  // judge -> hits per version
  // Transfer, per version: (output, real clip) pairs scored (0: n/a), mean DTW joint
  // error in the clip's unit and in % of height, outputs recognized as the style.
  std::array<int, 3> transfer_pairs{}, transfer_hits{};
  std::array<double, 3> transfer_error{}, transfer_percent{};
  bool copy_back = false;  // enhanced's source was filled from the input itself
};

struct DownstreamReport {
  std::string neutral;
  Protocol protocol = Protocol::family;
  Families families;
  std::map<std::string, Split> split;
  std::vector<DownstreamFold> folds;
  std::vector<DownstreamCell> cells;
  nlohmann::json config;
  double seconds = 0;
};

Result<DownstreamReport> run_downstream(const corpus::Corpus& corpus, const DownstreamOptions& options);

// DIR/downstream.json, DIR/downstream.md (the Fig. 7 tables: rows are folds, columns
// limited / enhanced / full, per method and split, with per-cell W/L of enhanced
// against limited and the sign-test p) and DIR/downstream.svg, written atomically.
nlohmann::json to_json(const DownstreamReport& report);
std::string to_markdown(const DownstreamReport& report);
Status write_downstream_report(const DownstreamReport& report, const std::string& dir);

}  // namespace stylefill::eval
