// stylefill synth: write a small procedural corpus of BVH files (the demo's data, and
// a corpus with known answers): a few actions in a neutral style and three styles
// that are exact per-DOF operators, plus one action captured only as neutral.
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "stylefill/bvh/writer.hpp"
#include "stylefill/motion/builder.hpp"
#include "stylefill/motion/procedural.hpp"

namespace stylefill::cli {

namespace {

struct SynthOptions {
  std::string outdir;
  double fps = 30.0;
  double seconds = 4.0;
  bool force = false;
};

int run_synth(const SynthOptions& o) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(o.outdir) && !fs::is_empty(o.outdir, ec) && !o.force)
    return report(make_error(ErrorCode::conflict, "folder is not empty (use --force)", o.outdir));
  fs::create_directories(o.outdir, ec);
  if (ec) return report(make_error(ErrorCode::io, "cannot create folder: " + ec.message(), o.outdir));
  // walk, wave and squat in every style; kick only neutral: its 3 cells are the holes.
  const std::vector<std::string> full = {"walk", "wave", "squat"};
  int written = 0;
  auto write = [&](const std::string& action, const std::string& style, const motion::Animation& a) -> Status {
    const std::string path = (fs::path(o.outdir) / (action + "_" + style + "_001.bvh")).string();
    SF_TRY(bvh::write_bvh_file(path, motion::to_document(a)));
    ++written;
    return {};
  };
  for (const auto& action : std::vector<std::string>{"walk", "wave", "squat", "kick"}) {
    auto neutral = motion::procedural_action(action, o.seconds, o.fps, 1);
    if (!neutral.ok()) return report(neutral.error());
    if (auto s = write(action, "neutral", *neutral); !s.ok()) return report(s.error());
    if (std::find(full.begin(), full.end(), action) == full.end()) continue;
    for (const auto& style : motion::procedural_styles()) {
      // The styled take is a different performance: another take of the action.
      auto take = motion::procedural_action(action, o.seconds, o.fps, 2);
      if (!take.ok()) return report(take.error());
      auto styled = motion::apply_style(*take, style);
      if (!styled.ok()) return report(styled.error());
      if (auto s = write(action, style.name, *styled); !s.ok()) return report(s.error());
    }
  }
  std::cout << "wrote " << written << " procedural clips to " << o.outdir << " (import with --name-template '{action}_{style}_{take}.bvh')\n";
  return kExitOk;
}

}  // namespace

void setup_synth(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* sub = app.add_subcommand("synth", "Write a small procedural BVH corpus (demo and test data)");
  sub->add_option("outdir", o->outdir, "Folder for the BVH files")->required();
  sub->add_option("--fps", o->fps, "Frames per second")->check(CLI::Range(1.0, 1000.0));
  sub->add_option("--seconds", o->seconds, "Clip length")->check(CLI::Range(0.5, 600.0));
  sub->add_flag("--force", o->force, "Write into a non-empty folder");
  sub->callback([o] { set_exit_code(run_synth(*o)); });
}

}  // namespace stylefill::cli
