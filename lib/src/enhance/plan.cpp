#include "stylefill/enhance/plan.hpp"

#include <omp.h>

#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <tuple>

#include "stylefill/corpus/coverage.hpp"
#include "stylefill/transfer/core.hpp"
#include "stylefill/transfer/spectrum_cache.hpp"

namespace stylefill::enhance {

namespace {

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

Status check_known(const std::vector<std::string>& asked, const std::vector<std::string>& known, const char* what) {
  for (const auto& a : asked)
    if (std::find(known.begin(), known.end(), a) == known.end())
      return make_error(ErrorCode::usage, std::string("unknown ") + what + " '" + a + "' (known: " + join(known) + ")");
  return {};
}

using CellKey = std::pair<std::string, std::string>;  // (action, style)

// The current inputs of fills on the library: the digests a fill made now would record,
// per topology and per (style, topology), computed once each.
class CurrentInputs {
 public:
  CurrentInputs(const std::vector<transfer::LibraryClip>& library, const std::string& neutral,
                const transfer::TransferSettings& settings)
      : library_(library), neutral_(neutral), settings_(settings_digest(settings)) {}

  // Whether the style has a source on the target's skeleton (a style database to build).
  bool fillable(const transfer::LibraryClip& target, const std::string& style) {
    return database(target, style).fillable;
  }

  FillInputs of(const transfer::LibraryClip& target, const std::string& style) {
    FillInputs in;
    in.target = target_digest(target);
    in.settings = settings_;
    in.style_database = database(target, style).digest;
    auto& ref = references_[target.skeleton];
    if (ref.empty()) ref = rotation_reference_digest(*target.motion->reference);
    in.rotation_reference = ref;
    return in;
  }

 private:
  const std::vector<transfer::LibraryClip>& library_;
  const std::string& neutral_;
  const std::string settings_;
  struct Database {
    bool fillable = false;
    std::string digest;
  };
  // The style database of (style, the target's skeleton), its clips listed once.
  const Database& database(const transfer::LibraryClip& target, const std::string& style) {
    const auto [it, fresh] = databases_.try_emplace({style, target.skeleton});
    if (fresh) {
      const auto clips = style_database_clips(library_, neutral_, style, target.skeleton);
      it->second = {!clips.empty(), style_database_digest(clips)};
    }
    return it->second;
  }

  std::map<std::pair<std::string, std::string>, Database> databases_;
  std::map<std::string, std::string> references_;
};

// Every generated clip of a wanted cell checked against what a fill would read now:
// the stale ones by cell. A clip is matched to its target by take (generated_take).
Result<std::map<CellKey, std::vector<StaleClip>>> find_stale(
    const corpus::Corpus& corpus, const corpus::Coverage& cov, const std::vector<corpus::ClipRecord>& generated,
    const std::map<std::string, std::vector<const transfer::LibraryClip*>>& neutral_of, CurrentInputs& current,
    const std::function<bool(const std::string&, const std::string&)>& wanted) {
  SF_ASSIGN(const auto recorded, corpus.provenance_member("$.inputs"));
  std::map<CellKey, std::vector<StaleClip>> out;
  for (const corpus::ClipRecord& g : generated) {
    if (!wanted(g.action, g.style)) continue;
    StaleClip sc{g.id, g.name, g.take, g.hash, {}, false};
    const transfer::LibraryClip* target = nullptr;
    if (const auto it = neutral_of.find(g.action); it != neutral_of.end())
      for (const transfer::LibraryClip* c : it->second)
        if (generated_take(c->take) == g.take) target = c;
    const corpus::CoverageCell* cell = cov.find(g.action, g.style);
    if (cell && cell->captured > 0) {
      sc.reasons.push_back(StaleReason::cell_captured);
      sc.removed = true;
    } else if (!target) {
      sc.reasons.push_back(StaleReason::target_removed);
      sc.removed = true;
    } else if (!current.fillable(*target, g.style)) {
      sc.reasons.push_back(StaleReason::cell_unfillable);
      sc.removed = true;
    } else if (const auto r = recorded.find(g.id); r == recorded.end() || r->second.empty()) {
      sc.reasons.push_back(StaleReason::unrecorded);
    } else {
      SF_ASSIGN(const FillInputs in, parse_inputs(r->second, corpus.path() + ": clip " + std::to_string(g.id)));
      sc.reasons = stale_reasons(in, current.of(*target, g.style));
    }
    if (!sc.reasons.empty()) out[{g.action, g.style}].push_back(std::move(sc));
  }
  return out;
}

// Each neutral clip's whole-clip skeletal power (Eq. 6) on its skeleton's layout (the
// first neutral clip's DOFs), clip by clip in parallel, by clip id. The spectra go to
// `spectra` when given: the style databases read the same ones.
std::map<std::int64_t, Eigen::VectorXd> neutral_powers(const std::vector<const transfer::LibraryClip*>& neutral,
                                                       const transfer::TransferSettings& settings,
                                                       transfer::SpectrumCache* spectra, int threads) {
  std::map<std::string, std::vector<motion::DofInfo>> layout;  // per skeleton
  for (const auto* c : neutral)
    if (!layout.count(c->skeleton)) layout[c->skeleton] = c->motion->dofs;
  spectral::FftPlans plans;
  for (const auto* c : neutral) plans.prepare(c->motion->frame_count);
  std::vector<Eigen::VectorXd> p(neutral.size());
  const int workers = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel num_threads(workers)
  {
    std::optional<spectral::FftScratch> scratch;
#pragma omp for schedule(dynamic)
    for (int i = 0; i < static_cast<int>(neutral.size()); ++i) {
      const transfer::LibraryClip& c = *neutral[i];
      const std::vector<motion::DofInfo>& on = layout.at(c.skeleton);
      std::shared_ptr<const transfer::ClipSpectrum> s = spectra ? spectra->find(c.motion, on) : nullptr;
      if (!s) {
        if (!scratch) scratch.emplace(std::max(1, plans.max_length()));
        // Without phases, as the style databases keep them (a target's are prepare_target's).
        s = std::make_shared<const transfer::ClipSpectrum>(transfer::clip_spectrum(*c.motion, on, plans, *scratch, false));
        if (spectra) spectra->put(c.motion, on, s);
      }
      p[i] = transfer::clip_power(*s, settings.power);
    }
  }
  std::map<std::int64_t, Eigen::VectorXd> power;
  for (std::size_t i = 0; i < neutral.size(); ++i) power[neutral[i]->id] = std::move(p[i]);
  return power;
}

}  // namespace

int Plan::stale_clips() const {
  int n = 0;
  for (const auto& c : stale) n += static_cast<int>(c.clips.size());
  return n;
}

std::vector<std::int64_t> Plan::removed() const {
  std::vector<std::int64_t> out;
  for (const auto& c : stale)
    for (const auto& g : c.clips)
      if (g.removed) out.push_back(g.id);
  return out;
}

int Plan::fillable() const {
  return static_cast<int>(std::count_if(cells.begin(), cells.end(), [](const PlanCell& c) { return c.unfillable.empty(); }));
}

long long Plan::total_frames() const {
  long long n = 0;
  for (const auto& c : cells)
    if (c.unfillable.empty()) n += c.expected_frames;
  return n;
}

std::string generated_take(const std::string& take) {
  return take.size() <= 60 ? take + "-gen" : take.substr(0, 60) + "-gen";
}

std::string generated_name(const std::string& input_name, const std::string& style) {
  std::string n = input_name + "--" + style;
  return n.size() <= 128 ? n : n.substr(0, 128);
}

namespace {

// The actions that have both `style` and neutral clips on the inputs' skeletons, nearest
// first by the smallest whole-clip skeletal-power distance of an input to one of their
// neutral clips. `other_skeleton` is set when the style exists only on another skeleton.
std::vector<SourceAction> source_actions(const std::vector<transfer::LibraryClip>& library, const std::string& neutral,
                                         const std::string& style, const std::set<std::string>& skeletons,
                                         const std::vector<PlannedInput>& inputs,
                                         const std::map<std::string, std::vector<const transfer::LibraryClip*>>& neutral_of,
                                         const std::map<std::int64_t, Eigen::VectorXd>& power, bool& other_skeleton) {
  std::map<std::string, std::pair<bool, bool>> has;
  for (const auto& c : library) {
    if (c.style != style && c.style != neutral) continue;
    if (!skeletons.count(c.skeleton)) {
      if (c.style == style) other_skeleton = true;
      continue;
    }
    (c.style == style ? has[c.action].second : has[c.action].first) = true;
  }
  std::vector<SourceAction> out;
  for (const auto& [a, h] : has) {
    if (!h.first || !h.second) continue;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& in : inputs) {
      const Eigen::VectorXd& pi = power.at(in.id);
      for (const transfer::LibraryClip* c : neutral_of.at(a))
        if (const Eigen::VectorXd& pc = power.at(c->id); pi.size() == pc.size()) best = std::min(best, (pi - pc).squaredNorm());
    }
    out.push_back({a, best});
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const SourceAction& x, const SourceAction& y) { return x.power_distance < y.power_distance; });
  return out;
}

}  // namespace

Result<Plan> make_plan(const corpus::Corpus& corpus, const std::vector<transfer::LibraryClip>& library,
                       const PlanFilter& filter, const transfer::TransferSettings& settings,
                       transfer::SpectrumCache* spectra, int threads) {
  SF_ASSIGN(const corpus::Coverage cov, corpus::coverage(corpus));
  Plan plan;
  plan.neutral = cov.neutral;
  SF_TRY(check_known(filter.styles, cov.styles, "style"));
  SF_TRY(check_known(filter.actions, cov.actions, "action"));
  auto wanted = [](const std::vector<std::string>& f, const std::string& x) {
    return f.empty() || std::find(f.begin(), f.end(), x) != f.end();
  };

  // Generated clips already stored, by (action, style, take).
  corpus::ClipFilter gen_filter;
  gen_filter.origin = corpus::Origin::generated;
  SF_ASSIGN(const std::vector<corpus::ClipRecord> generated, corpus.list_clips(gen_filter));
  std::map<std::tuple<std::string, std::string, std::string>, std::int64_t> have;  // the clip's id
  for (const auto& g : generated) have[{g.action, g.style, g.take}] = g.id;

  // The neutral clips by action (library order), and each one's whole-clip skeletal power.
  std::map<std::string, std::vector<const transfer::LibraryClip*>> neutral_of;
  std::vector<const transfer::LibraryClip*> neutral;
  for (const auto& c : library)
    if (c.style == cov.neutral) {
      neutral_of[c.action].push_back(&c);
      neutral.push_back(&c);
    }
  const std::map<std::int64_t, Eigen::VectorXd> power = neutral_powers(neutral, settings, spectra, threads);

  CurrentInputs current(library, cov.neutral, settings);
  SF_ASSIGN(const auto stale, find_stale(corpus, cov, generated, neutral_of, current, [&](const std::string& a, const std::string& st) {
    return wanted(filter.actions, a) && wanted(filter.styles, st);
  }));
  std::set<std::int64_t> refreshed;  // with refresh: the stale clips an input makes again
  for (const auto& [key, clips] : stale) {
    plan.stale.push_back({key.first, key.second, clips});
    for (const StaleClip& c : clips)
      if (!c.removed && filter.refresh) refreshed.insert(c.id);
  }

  for (const std::string& style : cov.styles) {
    if (style == cov.neutral || !wanted(filter.styles, style)) continue;
    for (const std::string& action : cov.actions) {
      if (!wanted(filter.actions, action)) continue;
      const corpus::CoverageCell* cell = cov.find(action, style);
      const bool no_captured = !cell || cell->captured == 0;
      const bool regen = filter.regenerate && cell && cell->captured == 0 && cell->generated > 0;
      if (!no_captured) continue;
      PlanCell pc;
      pc.action = action;
      pc.style = style;
      pc.replaces_generated = regen;
      std::set<std::string> skeletons;
      std::map<std::int64_t, const transfer::LibraryClip*> input_clip;
      if (const auto it = neutral_of.find(action); it != neutral_of.end())
        for (const transfer::LibraryClip* c : it->second) {
          pc.inputs.push_back({c->id, c->name, c->take, c->hash, c->motion->frame_count});
          skeletons.insert(c->skeleton);
          input_clip[c->id] = c;
        }
      if (filter.max_clips_per_cell > 0 && static_cast<int>(pc.inputs.size()) > filter.max_clips_per_cell)
        pc.inputs.resize(filter.max_clips_per_cell);
      bool all_done = !pc.inputs.empty();
      for (auto& in : pc.inputs) {
        const auto g = have.find({action, style, generated_take(in.take)});
        in.done = !regen && g != have.end() && !refreshed.count(g->second);
        if (!regen && g != have.end() && refreshed.count(g->second)) in.replaces = g->second;
        all_done &= in.done;
      }
      if (cell && cell->generated > 0 && all_done) continue;  // filled by an earlier run
      if (pc.inputs.empty()) {
        pc.unfillable = "no '" + cov.neutral + "' clip of action '" + action + "' to stylize";
        plan.cells.push_back(std::move(pc));
        continue;
      }
      bool other_skeleton = false;
      pc.source_actions = source_actions(library, cov.neutral, style, skeletons, pc.inputs, neutral_of, power, other_skeleton);
      if (pc.source_actions.empty())
        pc.unfillable = other_skeleton ? "style '" + style + "' exists only on another skeleton (skeleton mismatch)"
                                       : "style '" + style + "' exists in no action that also has '" + cov.neutral +
                                             "' clips";
      for (const auto& in : pc.inputs) {
        if (in.done) continue;
        pc.expected_frames += in.frames;
        pc.expected_bytes += 8LL * in.frames * input_clip.at(in.id)->motion->skeleton->channel_count();
      }
      plan.cells.push_back(std::move(pc));
    }
  }
  std::stable_sort(plan.cells.begin(), plan.cells.end(), [](const PlanCell& a, const PlanCell& b) {
    return std::tie(a.style, a.action) < std::tie(b.style, b.action);
  });
  std::stable_sort(plan.stale.begin(), plan.stale.end(), [](const StaleCell& a, const StaleCell& b) {
    return std::tie(a.style, a.action) < std::tie(b.style, b.action);
  });
  return plan;
}

}  // namespace stylefill::enhance
