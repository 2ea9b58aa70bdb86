// stylefill transfer: stylize one BVH clip, from explicit source/reference clips or
// from a corpus (source and reference chosen by skeletal power, paper §3.1).
#include <iostream>
#include <memory>
#include <span>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "stylefill/bvh/reader.hpp"
#include "stylefill/bvh/writer.hpp"
#include "stylefill/enhance/provenance.hpp"
#include "stylefill/library/library.hpp"
#include "stylefill/library/synthesize.hpp"
#include "stylefill/motion/builder.hpp"
#include "stylefill/transfer/pipeline.hpp"
#include "stylefill/transfer/settings_json.hpp"

namespace stylefill::cli {

namespace {

struct TransferOptions {
  std::string target, source, reference, output, corpus, style, method, config;
  bool no_foot_cleanup = false;
  bool json = false;
};

Result<motion::Animation> load_bvh(const std::string& path) {
  SF_ASSIGN(const bvh::BvhDocument doc, bvh::read_bvh_file(path));
  return motion::build_animation(doc);
}

Result<transfer::LibraryClip> library_clip(const motion::Animation& anim, const std::string& path,
                                           const std::string& style, std::int64_t id, const motion::MotionSettings& ms,
                                           const motion::RotationReferencePtr& reference) {
  SF_ASSIGN(motion::Motion m, motion::decompose(anim, ms, reference));
  return transfer::LibraryClip{id, path, "source", style, "", std::make_shared<const motion::Motion>(std::move(m)),
                               "explicit", "001"};
}

int run_transfer(const TransferOptions& o) {
  const bool explicit_mode = !o.source.empty() || !o.reference.empty();
  if (explicit_mode == !o.corpus.empty())
    return report(make_error(ErrorCode::usage, "give either --source and --reference, or --corpus and --style"));
  if (explicit_mode && (o.source.empty() || o.reference.empty()))
    return report(make_error(ErrorCode::usage, "--source and --reference go together"));
  if (!explicit_mode && o.style.empty()) return report(make_error(ErrorCode::usage, "--corpus needs --style"));

  auto settings = transfer::settings_from_options(o.config, o.method);
  if (!settings.ok()) return report(settings.error());
  transfer::TransferSettings st = *settings;
  if (o.no_foot_cleanup) st.foot_cleanup = false;

  auto target = load_bvh(o.target);
  if (!target.ok()) return report(target.error());

  std::vector<transfer::LibraryClip> clips;
  std::string neutral = "neutral", style = o.style.empty() ? "style" : o.style;
  if (explicit_mode) {
    auto ref_anim = load_bvh(o.reference);
    if (!ref_anim.ok()) return report(ref_anim.error());
    auto src_anim = load_bvh(o.source);
    if (!src_anim.ok()) return report(src_anim.error());
    const motion::Animation* all[] = {&*target, &*ref_anim, &*src_anim};
    const auto reference = motion::rotation_reference(all);
    auto ref = library_clip(*ref_anim, o.reference, neutral, 1, st.motion, reference);
    if (!ref.ok()) return report(ref.error());
    auto src = library_clip(*src_anim, o.source, style, 2, st.motion, reference);
    if (!src.ok()) return report(src.error());
    clips = {*ref, *src};
  } else {
    auto corpus = corpus::Corpus::open(o.corpus, corpus::OpenMode::read_only);
    if (!corpus.ok()) return report(corpus.error());
    auto n = library::neutral_style_of(*corpus);
    if (!n.ok()) return report(n.error());
    neutral = *n;
    auto lib = library::load_library(*corpus, st.motion);
    if (!lib.ok()) return report(lib.error());
    clips = std::move(lib).value();
  }
  // The one synthesis path enhance and eval take (library/synthesize.hpp), on one thread.
  const int frames = target->frame_count;
  auto synth = library::StyleSynthesizer::build(std::move(clips), neutral, style, st, std::span<const int>(&frames, 1), 1);
  if (!synth.ok()) return report(synth.error());
  auto results = (*synth)->run(std::span<const motion::Animation>(&*target, 1));
  auto& result = results.front();
  if (!result.ok()) return report(result.error());
  const transfer::StyleDb& db = (*synth)->db();
  if (auto s = bvh::write_bvh_file(o.output, motion::to_document(result->animation)); !s.ok()) return report(s.error());

  const auto& m = result->metrics;
  // Every clip with a share, in database order (a pair's share counts for both its clips).
  nlohmann::json used = nlohmann::json::array();
  for (std::size_t c = 0; c < db.clips().size(); ++c) {
    const double share = result->usage.clip_share[c];
    if (share <= 0) continue;
    const auto& clip = db.clips()[c];
    used.push_back({{"action", clip.action},
                    {"name", clip.name},
                    {"role", clip.style == db.neutral() ? "reference_neutral" : "source_style"},
                    {"share", share}});
  }
  if (o.json) {
    nlohmann::json j = {{"output", o.output},
                        {"method", transfer::to_string(st.method)},
                        {"style", style},
                        {"used", used},
                        {"quality", enhance::quality_json(m)},  // provenance's `quality`, key for key
                        {"settings", transfer::to_json(st)}};
    if (st.method == transfer::Method::segmented) j["segment_starts"] = result->usage.segment_starts;
    std::cout << j.dump(2) << '\n';
  } else {
    std::cout << "wrote " << o.output << " (" << result->animation.frame_count << " frames, method "
              << transfer::to_string(st.method) << ")\n";
    for (const auto& u : used)
      std::cout << "  from " << u["action"].get<std::string>() << ": " << u["role"].get<std::string>() << ' '
                << u["name"].get<std::string>() << ", share " << u["share"].get<double>() << '\n';
    std::cout << "  foot skate (skeleton heights/s): input " << m.skate_input << ", raw " << m.skate_raw
              << ", cleaned " << m.skate_clean << "; mean |DOF change| " << m.mean_abs_dof_change << '\n';
  }
  return kExitOk;
}

}  // namespace

void setup_transfer(CLI::App& app) {
  auto o = std::make_shared<TransferOptions>();
  CLI::App* sub = app.add_subcommand("transfer", "Stylize one BVH clip by spectral style transfer");
  sub->add_option("--target", o->target, "The neutral clip to stylize (BVH)")->required()->check(CLI::ExistingFile);
  sub->add_option("--source", o->source, "A clip in the target style (another action)")->check(CLI::ExistingFile);
  sub->add_option("--reference", o->reference, "The same action as --source, in the neutral style")->check(CLI::ExistingFile);
  sub->add_option("--corpus", o->corpus, "Choose source and reference from this corpus instead");
  sub->add_option("--style", o->style, "The style to transfer (with --corpus)");
  sub->add_option("-o,--output", o->output, "Output BVH")->required();
  sub->add_option("--method", o->method, "core, windowed, generalized or segmented (default: core, chosen by the evaluation)");
  sub->add_option("--config", o->config, "Transfer settings JSON (schemas/transfer-config.schema.json)")->check(CLI::ExistingFile);
  sub->add_flag("--no-foot-cleanup", o->no_foot_cleanup, "Keep foot sliding as the transfer leaves it");
  sub->add_flag("--json", o->json, "Machine-readable summary on stdout");
  sub->callback([o] { set_exit_code(run_transfer(*o)); });
}

}  // namespace stylefill::cli
