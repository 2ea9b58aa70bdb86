#include "stylefill/report/model.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "stylefill/base/label.hpp"
#include "stylefill/corpus/coverage.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/enhance/plan.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/report/eval_section.hpp"
#include "stylefill/report/positions.hpp"
#include "stylefill/transfer/foot_plants.hpp"

namespace stylefill::report {

namespace {

using Cell = std::pair<std::string, std::string>;

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// One clip for display: positions every `k`-th frame, contacts in display frames.
Result<nlohmann::json> clip_view(const corpus::Corpus& corpus, const corpus::ClipRecord& rec, double max_fps,
                                 std::map<std::int64_t, int>& skeleton_index, nlohmann::json& skeletons) {
  SF_ASSIGN(const motion::Animation anim, corpus.load_animation(rec.id));
  const motion::Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count();
  // Frame times are stored rounded (Bandai: 0.033333 s, 30.00003 fps): allow 0.1%.
  const int k = std::max(1, static_cast<int>(std::ceil(rec.fps / max_fps - 1e-3)));
  const int shown = anim.frame_count == 0 ? 0 : (anim.frame_count - 1) / k + 1;

  const std::vector<Eigen::Vector3d> all = motion::world_positions(anim);
  std::vector<Eigen::Vector3d> picked;
  picked.reserve(static_cast<std::size_t>(shown) * J);
  for (int f = 0; f < anim.frame_count; f += k)
    picked.insert(picked.end(), all.begin() + static_cast<std::ptrdiff_t>(f) * J,
                  all.begin() + static_cast<std::ptrdiff_t>(f + 1) * J);
  const double height = motion::skeleton_height(anim);
  auto enc = encode_positions(picked, shown, J, height);
  if (!enc.ok()) {
    Error e = enc.take_error();
    e.message = "clip " + std::to_string(rec.id) + " (" + rec.name + "): " + e.message;
    e.file = corpus.path();
    return e;
  }

  if (!skeleton_index.count(rec.skeleton_id)) {
    const std::vector<bool> root_path = motion::root_path_joints(anim);
    nlohmann::json names = nlohmann::json::array(), bones = nlohmann::json::array();
    for (int j = 0; j < J; ++j) {
      names.push_back(sk.joint(j).name);
      bones.push_back(root_path[j] ? -1 : sk.parent(j));
    }
    skeleton_index[rec.skeleton_id] = static_cast<int>(skeletons.size());
    skeletons.push_back({{"id", rec.skeleton_id}, {"names", names}, {"bone_parents", bones}});
  }

  nlohmann::json contacts = nlohmann::json::array();
  auto legs = transfer::find_legs(sk, transfer::FootSettings{});
  if (legs.ok()) {
    const transfer::Contacts c = transfer::detect_contacts(anim, *legs, transfer::FootSettings{});
    for (std::size_t l = 0; l < c.legs.size(); ++l) {
      nlohmann::json ranges = nlohmann::json::array();
      const auto& planted = c.planted[l];
      for (int f = 0; f < anim.frame_count;) {
        if (!planted[f]) {
          ++f;
          continue;
        }
        int last = f;
        while (last + 1 < anim.frame_count && planted[last + 1]) ++last;
        ranges.push_back({f / k, last / k});
        f = last + 1;
      }
      contacts.push_back({{"joint", c.legs[l].foot}, {"ranges", ranges}});
    }
  }

  nlohmann::json view = {{"id", rec.id},
                         {"name", rec.name},
                         {"action", rec.action},
                         {"style", rec.style},
                         {"take", rec.take},
                         {"origin", corpus::origin_name(rec.origin)},
                         {"fps", rec.fps / k},
                         {"frames", shown},
                         {"step_frames", k},
                         {"source_frames", rec.frame_count},
                         {"skeleton", skeleton_index[rec.skeleton_id]},
                         {"height", height},
                         {"hash", rec.hash},
                         {"positions",
                          {{"frames", enc->frames},
                           {"joints", enc->joints},
                           {"origin", enc->origin},
                           {"step", enc->step},
                           {"data", enc->data}}},
                         {"contacts", contacts},
                         {"provenance", nullptr},
                         {"input", nullptr},
                         {"example", nullptr}};
  return view;
}

}  // namespace

Result<nlohmann::json> build_report(const corpus::Corpus& corpus, const ReportOptions& options) {
  if (!(options.max_fps > 0) || !std::isfinite(options.max_fps))
    return make_error(ErrorCode::usage, "--max-fps must be a positive number");
  SF_ASSIGN(const corpus::Coverage cov, corpus::coverage(corpus));
  for (const auto& [a, s] : options.cells) {
    if (!std::binary_search(cov.actions.begin(), cov.actions.end(), a))
      return make_error(ErrorCode::usage, "--cells: unknown action '" + a + "' (known: " + join(cov.actions) + ")");
    if (!std::binary_search(cov.styles.begin(), cov.styles.end(), s))
      return make_error(ErrorCode::usage, "--cells: unknown style '" + s + "' (known: " + join(cov.styles) + ")");
  }

  // Missing cells: fillable or not, per the plan with default settings.
  const transfer::TransferSettings settings;
  SF_ASSIGN(const auto library, library::load_library(corpus, settings.motion));
  SF_ASSIGN(const enhance::Plan plan, enhance::make_plan(corpus, library, enhance::PlanFilter{}, settings));
  std::map<Cell, std::string> planned;  // cell -> "" (fillable) or why not
  for (const auto& c : plan.cells) planned[{c.action, c.style}] = c.unfillable;

  SF_ASSIGN(const std::vector<corpus::ClipRecord> records, corpus.list_clips());
  std::map<Cell, std::vector<std::int64_t>> clips_of;
  std::map<std::int64_t, const corpus::ClipRecord*> by_id;
  for (const auto& r : records) {
    clips_of[{r.action, r.style}].push_back(r.id);
    by_id[r.id] = &r;
  }

  // Which clips to embed: the chosen cells' clips, then the generated clips' inputs
  // and examples (provenance is read once per generated clip).
  const std::set<Cell> chosen(options.cells.begin(), options.cells.end());
  std::set<std::int64_t> shown;
  std::map<std::int64_t, nlohmann::json> provenance;
  std::map<std::int64_t, std::pair<std::int64_t, std::int64_t>> comparisons;  // id -> (input, example)
  for (const auto& r : records) {
    if (!chosen.empty() && !chosen.count({r.action, r.style})) continue;
    shown.insert(r.id);
    if (r.origin != corpus::Origin::generated) continue;
    SF_ASSIGN(const std::optional<nlohmann::json> prov, corpus.provenance(r.id));
    if (!prov) continue;
    SF_ASSIGN(const enhance::ProvenanceLinks links,
              enhance::read_provenance_links(*prov, corpus.path() + ": clip " + std::to_string(r.id)));
    comparisons[r.id] = {links.derived_from, links.main_source()};
    for (const std::int64_t linked : {links.derived_from, links.main_source()})
      if (by_id.count(linked)) shown.insert(linked);
    provenance[r.id] = *prov;
  }

  nlohmann::json skeletons = nlohmann::json::array();
  std::map<std::int64_t, int> skeleton_index;
  nlohmann::json clips = nlohmann::json::object();
  int captured = 0, generated = 0;
  for (const std::int64_t id : shown) {
    const corpus::ClipRecord& rec = *by_id.at(id);
    SF_ASSIGN(nlohmann::json view, clip_view(corpus, rec, options.max_fps, skeleton_index, skeletons));
    if (auto p = provenance.find(id); p != provenance.end()) {
      const auto [input, example] = comparisons.at(id);
      if (shown.count(input)) view["input"] = input;
      if (shown.count(example)) view["example"] = example;
      view["provenance"] = p->second;
    }
    clips[std::to_string(id)] = std::move(view);
  }
  for (const auto& r : records) (r.origin == corpus::Origin::generated ? generated : captured) += 1;

  nlohmann::json cells = nlohmann::json::array();
  for (const auto& a : cov.actions)
    for (const auto& s : cov.styles) {
      const corpus::CoverageCell* c = cov.find(a, s);
      std::string status = c ? (c->captured > 0 ? "captured" : "generated") : "missing";
      std::string reason;
      if (!c) {
        const auto p = planned.find({a, s});
        if (p == planned.end())
          reason = s == cov.neutral ? "neutral clips are captured, never synthesized"
                                    : "the enhancement plan does not include this cell";
        else
          reason = p->second;
        if (!reason.empty()) status = "unfillable";
      }
      nlohmann::json ids = nlohmann::json::array();
      for (const std::int64_t id : clips_of[{a, s}])
        if (shown.count(id)) ids.push_back(id);
      cells.push_back({{"action", a},
                       {"style", s},
                       {"status", status},
                       {"captured", c ? c->captured : 0},
                       {"generated", c ? c->generated : 0},
                       {"reason", reason},
                       {"clips", ids}});
    }

  nlohmann::json evaluation = nullptr;
  if (!options.eval_dir.empty()) {
    SF_ASSIGN(evaluation, eval_section(options.eval_dir));
  }
  const std::string path = corpus.path();
  return nlohmann::json{
      {"format", "stylefill-report"},
      {"version", 1},
      {"tool", {{"name", kToolName}, {"version", kVersion}, {"git_commit", kGitCommit}}},
      {"corpus",
       {{"name", path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1)},
        {"neutral", cov.neutral},
        {"clips", records.size()},
        {"captured", captured},
        {"generated", generated},
        {"shown", shown.size()}}},
      {"actions", cov.actions},
      {"styles", cov.styles},
      {"cells", cells},
      {"skeletons", skeletons},
      {"clips", clips},
      {"eval", evaluation}};
}

}  // namespace stylefill::report
