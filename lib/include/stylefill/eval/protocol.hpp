#pragma once
// What an evaluation hides, and which part of it may be looked at while choosing
// settings (issue: honest evaluation).
//  - cell:   each (action, style) cell is hidden alone; the action's other styles stay.
//  - action: every styled clip of the action is hidden (the real use: an action
//            captured only in the neutral style).
//  - family: every styled clip of the action's whole family is hidden (walk,
//            walk-back, walk-left and walk-right go together): the situation of
//            Bandai-1's 84 missing cells, whose actions have no styled relative.
// Hidden clips reach nothing: not the synthesis, not the rotation reference, not the
// judge's training or standardisation. In the action and family protocols the judge
// never sees any clip of the hidden actions at all.
//
// The dev/test split is by family, so every protocol uses the same one: families are
// taken in the order of SHA-256("stylefill-split-v1:" + family) and each goes to the
// split with fewer evaluable cells so far (dev on ties). The rule looks at names and
// cell counts only, never at scores. Settings are chosen on dev; headlines are test.

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "stylefill/base/result.hpp"

namespace stylefill::eval {

enum class Protocol { cell, action, family };
std::string to_string(Protocol p);
Result<Protocol> parse_protocol(const std::string& s);

enum class Split { dev, test };
std::string to_string(Split s);

// action -> family.
using Families = std::map<std::string, std::string>;

// The default family of an action: its name up to the first '-' ("walk-left" -> "walk").
std::string default_family(const std::string& action);

// Families for `actions`: the default rule, overridden by `spec`, a list
// "FAMILY=ACTION+ACTION;FAMILY=ACTION" (e.g. "greet=bye+byebye"). An action named in
// the spec that is not in `actions`, or named twice, is a usage error.
Result<Families> make_families(const std::vector<std::string>& actions, const std::string& spec);

// The split of each family (see above), from the number of evaluable cells per family.
std::map<std::string, Split> assign_split(const std::map<std::string, int>& cells_per_family);

// One unit of hiding: what is held out together, and the cells scored with it.
struct Fold {
  std::string name;                                      // "walk", "walk:angry", ...
  std::vector<std::string> actions;                      // actions whose cells are scored
  std::vector<std::pair<std::string, std::string>> cells;  // (action, style), scored
  // Cell folds hide the clips of their one cell; action and family folds hide every
  // styled clip of `excluded_actions` (the whole family, scored or not), and the judge
  // trains on no clip of those actions, neutral ones included.
  std::set<std::string> excluded_actions;
  // Whether a clip labelled (action, style) is hidden from synthesis and judge.
  bool hides(const std::string& action, const std::string& style, const std::string& neutral) const;
  // Whether the judge may train on a clip labelled so.
  bool judge_may_see(const std::string& action, const std::string& style, const std::string& neutral) const;
};

// The folds of `protocol` over the evaluable `cells` (cells with real clips whose
// action has neutral clips), in the order of first appearance; `families` covers
// every action of the corpus.
std::vector<Fold> make_folds(Protocol protocol, const std::vector<std::pair<std::string, std::string>>& cells,
                             const Families& families);

}  // namespace stylefill::eval
