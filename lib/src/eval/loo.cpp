#include "stylefill/eval/loo.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "stylefill/enhance/library.hpp"
#include "stylefill/eval/classifier.hpp"
#include "stylefill/eval/features.hpp"
#include "stylefill/eval/metrics.hpp"
#include "stylefill/eval/table1.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/transfer/pipeline.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::eval {

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

struct ClipData {
  const transfer::LibraryClip* lib = nullptr;
  motion::Animation anim;
  Eigen::VectorXd features;
};

}  // namespace

Result<MethodSpec> parse_method_spec(const std::string& spec) {
  MethodSpec m;
  m.name = spec;
  const auto parts = split(spec, '+');
  if (parts.empty()) return make_error(ErrorCode::usage, "empty method");
  if (parts[0] == "identity") {
    m.identity = true;
    if (parts.size() > 1) return make_error(ErrorCode::usage, "identity takes no modifiers");
    return m;
  }
  SF_ASSIGN(m.settings.method, transfer::parse_method(parts[0]));
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    const auto eq = p.find('=');
    const std::string key = p.substr(0, eq), value = eq == std::string::npos ? "" : p.substr(eq + 1);
    nlohmann::json j;
    if (key == "nofoot") j["foot_cleanup"] = false;
    else if (key == "sall") j["s_over_ac"] = false;
    else if (key == "dc") j["dc_policy"] = value;
    else if (key == "pair") j["pairing"] = value;
    else if (key == "sel") j["selection"] = value;
    else if (key == "phase") j["phase_term"] = value;
    else if (key == "k") j["k_neighbours"] = std::atoi(value.c_str());
    else if (key == "win") {
      j["window_seconds"] = nlohmann::json::array();
      for (const auto& w : split(value, '/')) j["window_seconds"].push_back(std::atof(w.c_str()));
    } else {
      return make_error(ErrorCode::usage, "unknown method modifier '" + p + "' in '" + spec +
                                              "' (known: nofoot, sall, dc=, pair=, sel=, phase=, k=, win=)");
    }
    SF_ASSIGN(m.settings, transfer::settings_from_json(j, "method '" + spec + "'", m.settings));
  }
  return m;
}

Result<EvalReport> run_eval(const corpus::Corpus& corpus, const EvalOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.threads > 0) omp_set_num_threads(o.threads);
  SF_ASSIGN(const std::string neutral, enhance::neutral_style_of(corpus));
  SF_ASSIGN(const std::vector<transfer::LibraryClip> library, enhance::load_library(corpus, {}));
  EvalReport rep;
  rep.neutral = neutral;
  std::map<std::int64_t, ClipData> data;
  std::set<std::string> styles, actions;
  for (const auto& c : library) {
    styles.insert(c.style);
    actions.insert(c.action);
    ClipData d;
    d.lib = &c;
    SF_ASSIGN(d.anim, corpus.load_animation(c.id));
    data[c.id] = std::move(d);
  }
  std::vector<ClipData*> all;
  for (auto& [id, d] : data) all.push_back(&d);
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(all.size()); ++i) all[i]->features = clip_features(all[i]->anim);
  rep.styles.assign(styles.begin(), styles.end());
  rep.actions.assign(actions.begin(), actions.end());

  // Per action: mean features of its neutral clips (the origin of style deltas).
  std::map<std::string, Eigen::VectorXd> neutral_mean;
  std::map<std::string, int> neutral_count;
  for (auto& [id, d] : data)
    if (d.lib->style == neutral) {
      auto& m = neutral_mean[d.lib->action];
      m = m.size() ? Eigen::VectorXd(m + d.features) : d.features;
      ++neutral_count[d.lib->action];
    }
  for (auto& [a, m] : neutral_mean) m /= neutral_count[a];

  // Cells to evaluate.
  std::vector<std::pair<std::string, std::string>> cells = o.cells;
  if (cells.empty())
    for (const auto& a : rep.actions)
      for (const auto& s : rep.styles) {
        if (s == neutral || !neutral_mean.count(a)) continue;
        bool has = false;
        for (const auto& c : library) has |= c.action == a && c.style == s;
        if (has) cells.push_back({a, s});
      }
  for (const auto& [a, s] : cells) {
    bool has = false;
    for (const auto& c : library) has |= c.action == a && c.style == s;
    if (!has || !neutral_mean.count(a) || s == neutral)
      return make_error(ErrorCode::usage, "cell " + a + ":" + s + " cannot be held out (it needs real clips, and '" +
                                              neutral + "' clips of its action)");
  }
  std::vector<int> ks = {0};
  for (int k : o.restricted_k)
    if (k > 0) ks.push_back(k);

  struct Task {
    std::size_t cell;
    int k;
  };
  std::vector<Task> tasks;
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (int k : ks) tasks.push_back({c, k});
  std::vector<std::vector<CellResult>> results(tasks.size());
  std::vector<std::optional<Error>> errors(tasks.size());

#pragma omp parallel for schedule(dynamic, 1)
  for (int ti = 0; ti < static_cast<int>(tasks.size()); ++ti) {
    const auto& [action, style] = cells[tasks[ti].cell];
    const int k = tasks[ti].k;
    // Training set: every real clip with a neutral reference, minus the held-out cell.
    std::vector<Eigen::VectorXd> x;
    std::vector<std::string> y;
    for (const auto& [id, d] : data) {
      if (d.lib->action == action && d.lib->style == style) continue;
      if (!neutral_mean.count(d.lib->action)) continue;
      x.push_back(d.features - neutral_mean.at(d.lib->action));
      y.push_back(d.lib->style);
    }
    const StyleClassifier clf = StyleClassifier::train(x, y);
    std::vector<const ClipData*> hidden, inputs;
    std::vector<transfer::LibraryClip> rest;
    for (const auto& [id, d] : data) {
      if (d.lib->action == action && d.lib->style == style) hidden.push_back(&d);
      else rest.push_back(*d.lib);
      if (d.lib->action == action && d.lib->style == neutral) inputs.push_back(&d);
    }
    // Restricted database: only the k source actions nearest in skeletal power.
    std::vector<std::string> sources;
    {
      spectral::FftPlans plans;
      transfer::TransferSettings st;
      auto db = transfer::StyleDb::build(rest, neutral, style, st, plans);
      if (!db.ok()) {
        errors[ti] = db.take_error();
        continue;
      }
      for (const auto* in : inputs) plans.prepare(in->lib->motion->frame_count);
      spectral::FftScratch scratch(plans.max_length());
      const auto dist = (*db)->action_distances((*db)->clip_power(*inputs.front()->lib->motion, plans, scratch));
      for (const auto& [a, dd] : dist) sources.push_back(a);
    }
    if (k > 0) {
      sources.resize(std::min<std::size_t>(sources.size(), k));
      std::vector<transfer::LibraryClip> kept;
      for (auto& c : rest)
        if (c.action == action || std::find(sources.begin(), sources.end(), c.action) != sources.end())
          kept.push_back(c);
      rest = std::move(kept);
    }
    // The hidden clips' own numbers do not depend on the method: once per cell.
    double jerk_real = 0, skate_real = 0;
    for (const auto* h : hidden) {
      jerk_real += jerk(h->anim) / hidden.size();
      transfer::TransferSettings st;
      auto legs = transfer::find_legs(*h->anim.skeleton, st.feet);
      if (!legs.ok()) continue;
      const auto c = transfer::detect_contacts(h->anim, *legs, st.feet);
      skate_real += transfer::foot_skate(h->anim, c, motion::skeleton_height(h->anim)) / hidden.size();
    }
    for (const MethodSpec& method : o.methods) {
      CellResult r;
      r.jerk_real = jerk_real;
      r.skate_real = skate_real;
      r.action = action;
      r.style = style;
      r.method = method.name;
      r.restricted_k = k;
      r.source_actions = sources;
      for (const auto* h : hidden) {
        ++r.real;
        r.real_hit += clf.predict(h->features - neutral_mean.at(action)) == style;
      }
      for (const auto* in : inputs) {
        ++r.identity;
        r.identity_hit += clf.predict(in->features - neutral_mean.at(action)) == style;
      }
      std::vector<motion::Animation> outputs;
      std::vector<transfer::ClipMetrics> metrics;
      if (method.identity) {
        for (const auto* in : inputs) {
          outputs.push_back(in->anim);
          metrics.push_back({});
        }
      } else {
        spectral::FftPlans plans;
        auto db = transfer::StyleDb::build(rest, neutral, style, method.settings, plans);
        if (!db.ok()) {
          errors[ti] = db.take_error();
          break;
        }
        for (const auto* in : inputs) plans.prepare(in->anim.frame_count);
        transfer::Workspace ws(**db, plans, method.settings);
        for (const auto* in : inputs) {
          auto out = transfer::stylize_clip(in->anim, **db, method.settings, plans, ws);
          if (!out.ok()) {
            errors[ti] = out.take_error();
            break;
          }
          outputs.push_back(std::move(out->animation));
          metrics.push_back(out->metrics);
        }
        if (errors[ti]) break;
      }
      const double nin = static_cast<double>(inputs.size());
      for (std::size_t i = 0; i < outputs.size(); ++i) {
        const motion::Animation& out = outputs[i];
        const Eigen::VectorXd f = clip_features(out);
        const std::string pred = clf.predict(f - neutral_mean.at(action));
        r.predicted.push_back(pred);
        ++r.synth;
        r.synth_hit += pred == style;
        double ratio = 0, np = 0, de = 0, dp = 0;
        auto mo = motion::decompose(out, {}, inputs[i]->lib->motion->reference);
        for (const auto* h : hidden) {
          const double dn = (clf.standardize(inputs[i]->features) - clf.standardize(h->features)).norm();
          const double ds = (clf.standardize(f) - clf.standardize(h->features)).norm();
          ratio += (dn > 0 ? ds / dn : 1.0) / hidden.size();
          if (mo.ok()) np += npss(*mo, *h->lib->motion) / hidden.size();
          const JointError je = dtw_joint_error(out, h->anim);
          de += je.mean / hidden.size();
          dp += je.percent_height / hidden.size();
        }
        r.distance_ratio += ratio / nin;
        r.npss += np / nin;
        r.dtw_error += de / nin;
        r.dtw_percent += dp / nin;
        r.skate_input += metrics[i].skate_input / nin;
        r.skate_output += (method.identity ? metrics[i].skate_input : metrics[i].skate_clean) / nin;
        r.jerk_input += jerk(inputs[i]->anim) / nin;
        r.jerk_output += jerk(out) / nin;
        r.root_deviation = std::max(r.root_deviation, metrics[i].max_root_path_deviation);
        r.bone_deviation = std::max(r.bone_deviation, bone_length_deviation(out, inputs[i]->anim));
        r.non_finite += non_finite_count(out);
      }
      if (method.identity) {
        // The identity's skate is the input's: measure it with the same contacts.
        transfer::TransferSettings st;
        for (std::size_t i = 0; i < inputs.size(); ++i) {
          auto legs = transfer::find_legs(*inputs[i]->anim.skeleton, st.feet);
          if (!legs.ok()) continue;
          const auto c = transfer::detect_contacts(inputs[i]->anim, *legs, st.feet);
          const double s = transfer::foot_skate(inputs[i]->anim, c, motion::skeleton_height(inputs[i]->anim));
          r.skate_input += s / nin;
          r.skate_output += s / nin;
        }
      }
      results[ti].push_back(std::move(r));
    }
  }
  for (const auto& e : errors)
    if (e) return *e;
  for (auto& v : results)
    for (auto& r : v) rep.rows.push_back(std::move(r));
  rep.table1 = table1(library, neutral);
  nlohmann::json methods = nlohmann::json::array();
  for (const auto& m : o.methods)
    methods.push_back({{"name", m.name}, {"settings", m.identity ? nlohmann::json() : transfer::to_json(m.settings)}});
  rep.config = {{"methods", methods}, {"cells", cells.size()}, {"restricted_k", ks}, {"threads", omp_get_max_threads()}};
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace stylefill::eval
