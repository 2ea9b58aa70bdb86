// stylefill eval: held-out evaluation of the transfer methods on a corpus
// (protocols cell, action, family; dev/test split; four judges).
#include <cmath>
#include <cstdio>
#include <limits>
#include <iostream>

#include "commands.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/eval/downstream.hpp"
#include "stylefill/eval/heterogeneous.hpp"
#include "stylefill/eval/loo.hpp"
#include "stylefill/eval/report.hpp"

namespace stylefill::cli {

namespace {

struct EvalOptions {
  std::string db, report_dir, holdout = "all", families;
  std::vector<std::string> methods = {"identity", "core", "windowed", "generalized"};
  std::vector<std::string> protocols = {"family"};
  std::vector<int> restricted;
  int threads = 0;
  bool disjoint_judges = false;
  bool downstream = false;
  bool heterogeneous = false;
  std::vector<std::string> pairs;
  bool segment_reference = false;
  double crossfade = std::numeric_limits<double>::quiet_NaN();  // unset: HeterogeneousOptions' default
};

// The --methods list, parsed (eval/loo.hpp's modifiers).
Result<std::vector<eval::MethodSpec>> parse_methods(const std::vector<std::string>& names) {
  std::vector<eval::MethodSpec> out;
  for (const auto& m : names) {
    SF_ASSIGN(eval::MethodSpec spec, eval::parse_method_spec(m));
    out.push_back(std::move(spec));
  }
  return out;
}

// --heterogeneous: joined clips of two actions, scored per segment (eval/heterogeneous.hpp).
int run_heterogeneous(const EvalOptions& o) {
  if (o.downstream || o.disjoint_judges || !o.restricted.empty() || o.holdout != "all" ||
      o.protocols != std::vector<std::string>{"family"})
    return report(make_error(ErrorCode::usage, "--heterogeneous uses the family protocol and does not take --downstream, "
                                               "--disjoint-judges, --restricted, --holdout or --protocol"));
  eval::HeterogeneousOptions h;
  h.families = o.families;
  h.threads = o.threads;
  if (!std::isnan(o.crossfade)) h.crossfade_seconds = o.crossfade;
  h.segment_reference = o.segment_reference;
  auto methods = parse_methods(o.methods);
  if (!methods.ok()) return report(methods.error());
  h.methods = std::move(*methods);
  for (const std::string& p : o.pairs) {
    const auto gt = p.find('>');
    if (gt == std::string::npos || gt == 0 || gt + 1 == p.size() || p.find('>', gt + 1) != std::string::npos)
      return report(make_error(ErrorCode::usage, "--pairs: '" + p + "' is not FIRST>SECOND"));
    h.pairs.push_back({p.substr(0, gt), p.substr(gt + 1)});
  }
  auto corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!corpus.ok()) return report(corpus.error());
  auto rep = eval::run_heterogeneous(*corpus, h);
  if (!rep.ok()) return report(rep.error());
  if (auto s = eval::write_heterogeneous_report(*rep, o.report_dir); !s.ok()) return report(s.error());
  const nlohmann::json j = eval::to_json(*rep);
  for (const char* split : {"test", "dev"}) {
    const auto& sm = j["summary"][split];
    if (sm["items"] == 0) continue;
    std::printf("%-4s %3d joined clips   recognition (ridge), first / second segment\n", split, sm["items"].get<int>());
    for (const auto& [name, m] : sm["methods"].items())
      std::printf("  %-28s %5.1f%% / %5.1f%%\n", name.c_str(), 100 * m["recognition"]["ridge"]["first"].get<double>(),
                  100 * m["recognition"]["ridge"]["second"].get<double>());
    std::printf("  %-28s %5.1f%% / %5.1f%%\n", "(real)", 100 * sm["truth"]["ridge"]["first"].get<double>(),
                100 * sm["truth"]["ridge"]["second"].get<double>());
  }
  std::cout << "report: " << o.report_dir << "/heterogeneous.md (" << rep->seconds << " s)\n";
  return kExitOk;
}

// --downstream: the Fig. 7 experiment (eval/downstream.hpp) instead of the method table.
int run_downstream(const EvalOptions& o) {
  if (o.protocols.size() != 1)
    return report(make_error(ErrorCode::usage, "--downstream takes one --protocol (cell, action or family)"));
  if (o.disjoint_judges || !o.restricted.empty())
    return report(make_error(ErrorCode::usage, "--downstream does not take --disjoint-judges or --restricted"));
  eval::DownstreamOptions d;
  auto protocol = eval::parse_protocol(o.protocols.front());
  if (!protocol.ok()) return report(protocol.error());
  d.protocol = *protocol;
  d.families = o.families;
  d.threads = o.threads;
  if (o.holdout != "all") {
    auto cells = parse_cell_list(o.holdout, "--holdout");
    if (!cells.ok()) return report(cells.error());
    d.cells = *cells;
  }
  auto corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!corpus.ok()) return report(corpus.error());
  auto rep = eval::run_downstream(*corpus, d);
  if (!rep.ok()) return report(rep.error());
  if (auto s = eval::write_downstream_report(*rep, o.report_dir); !s.ok()) return report(s.error());
  const nlohmann::json j = eval::to_json(*rep);
  for (const char* split : {"test", "dev"}) {
    const auto& all = j["summary"][split]["all"];
    if (all["cells"] == 0) continue;
    std::printf("%-4s %3d cells, %3d real clips  classifier (ridge) limited %5.1f%%  enhanced %5.1f%%  full %5.1f%%\n",
                split, all["cells"].get<int>(), all["real_clips"].get<int>(),
                100 * all["classifier"]["ridge"]["limited"].get<double>(),
                100 * all["classifier"]["ridge"]["enhanced"].get<double>(),
                100 * all["classifier"]["ridge"]["full"].get<double>());
  }
  std::cout << "report: " << o.report_dir << "/downstream.md (" << rep->seconds << " s)\n";
  return kExitOk;
}

int run_eval(const EvalOptions& o) {
  if (o.heterogeneous) return run_heterogeneous(o);
  if (!o.pairs.empty() || !std::isnan(o.crossfade) || o.segment_reference)
    return report(make_error(ErrorCode::usage, "--pairs, --crossfade and --segment-reference belong to --heterogeneous"));
  if (o.downstream) return run_downstream(o);
  eval::EvalOptions eo;
  eo.threads = o.threads;
  eo.restricted_k = o.restricted;
  eo.families = o.families;
  eo.disjoint_judges = o.disjoint_judges;
  auto methods = parse_methods(o.methods);
  if (!methods.ok()) return report(methods.error());
  eo.methods = std::move(*methods);
  eo.protocols.clear();
  for (const auto& p : o.protocols) {
    auto protocol = eval::parse_protocol(p);
    if (!protocol.ok()) return report(protocol.error());
    eo.protocols.push_back(*protocol);
  }
  if (o.holdout != "all") {
    auto cells = parse_cell_list(o.holdout, "--holdout");
    if (!cells.ok()) return report(cells.error());
    for (auto& [action, style] : *cells) eo.cells.push_back({std::move(action), std::move(style)});
  }
  auto corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!corpus.ok()) return report(corpus.error());
  auto rep = eval::run_eval(*corpus, eo);
  if (!rep.ok()) return report(rep.error());
  if (auto s = eval::write_report(*rep, o.report_dir); !s.ok()) return report(s.error());
  for (eval::Protocol p : eo.protocols) {
    std::printf("protocol %-6s  recognition test  dev     real test  dev      identity*  content  keeps  jerk  low-foot\n",
                eval::to_string(p).c_str());
    const auto test = eval::summarize(*rep, {p, eval::Split::test, 0, "ridge"});
    const auto dev = eval::summarize(*rep, {p, eval::Split::dev, 0, "ridge"});
    for (const auto& s : test) {
      const eval::MethodSummary* d = nullptr;
      for (const auto& x : dev)
        if (x.method == s.method) d = &x;
      // jerk and low-foot speed as multiples of the hidden real clips'.
      std::printf("  %-28s %6.1f%%  %6.1f%%  %6.1f%%  %6.1f%%  %6.1f%%  %6.1f%%  %-5s  %4.2f  %4.2f\n", s.method.c_str(),
                  100 * s.recognition, d ? 100 * d->recognition : 0.0, 100 * s.recognition_real,
                  d ? 100 * d->recognition_real : 0.0, 100 * s.recognition_identity, 100 * s.content,
                  s.keeps_action && (!d || d->keeps_action) ? "yes" : "no", s.jerk_real > 0 ? s.jerk_output / s.jerk_real : 0.0,
                  s.low_foot_real > 0 ? s.low_foot_output / s.low_foot_real : 0.0);
    }
  }
  std::cout << "* identity (the neutral input) is measured: every fill of an action is the same clip, so it reads as chance\n"
               "  content: test fills read as their own action; keeps: >= 0.9x the unchanged input's rate on test and dev;\n"
               "  jerk, low-foot: test output / the hidden real clips'\n";
  std::cout << "report: " << o.report_dir << "/index.md (" << rep->seconds << " s)\n";
  return kExitOk;
}

}  // namespace

void setup_eval(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* sub = app.add_subcommand("eval", "Held-out evaluation: does a filled cell carry its style?");
  sub->add_option("db", o->db, "Corpus database")->required();
  sub->add_option("--report", o->report_dir, "Folder for eval.json, index.md and recognition.svg")->required();
  sub->add_option("--protocol", o->protocols,
                  "What is hidden together: cell, action or family (several: cell,action,family)")
      ->delimiter(',');
  sub->add_option("--families", o->families,
                  "Family overrides, FAMILY=ACTION+ACTION;... (default: an action's name up to its first '-')");
  sub->add_option("--holdout", o->holdout, "'all' or ACTION:STYLE,... cells to score");
  sub->add_option("--methods", o->methods,
                  "Methods, e.g. identity,copy,default,core,core+sel=power,windowed+win=1.0; each '+' modifier is a "
                  "setting's alias (KEY=VALUE, or a flag that turns it off): " + eval::method_modifiers())
      ->delimiter(',');
  sub->add_option("--restricted", o->restricted, "Also evaluate with only the k nearest source actions (e.g. 1,3)")
      ->delimiter(',');
  sub->add_option("--threads", o->threads, "Worker threads")->check(CLI::Range(1, 256));
  sub->add_flag("--disjoint-judges", o->disjoint_judges,
                "Split the visible actions in two halves: styles from one, judges trained on the other, then swapped");
  sub->add_flag("--downstream", o->downstream,
                "Fig. 7: train a style classifier and a same-action transfer on the limited, enhanced and full "
                "corpus and score them on the held-out real clips (writes downstream.json/.md/.svg)");
  sub->add_flag("--heterogeneous", o->heterogeneous,
                "Join two neutral clips of different families, stylize the joined clip, score each segment against "
                "the joined real clips (writes heterogeneous.json/.md)");
  sub->add_option("--pairs", o->pairs, "--heterogeneous: FIRST>SECOND,... action pairs (default: the rule in "
                                       "eval/heterogeneous.hpp)")
      ->delimiter(',');
  sub->add_option("--crossfade", o->crossfade, "--heterogeneous: overlap of the joined clips, seconds (default 0.2)")
      ->check(CLI::Range(0.0, 10.0));
  sub->add_flag("--segment-reference", o->segment_reference,
                "--heterogeneous: also score each method on the two clips stylized apart and then joined (a reference "
                "told where the join is)");
  sub->callback([o] { set_exit_code(run_eval(*o)); });
}

}  // namespace stylefill::cli
