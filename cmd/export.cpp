// stylefill export DB OUT : writes OUT/{action}/{style}/{name}.bvh and manifest.json, or
// (--format npz) one NumPy archive OUT for learning code.
#include <iostream>
#include <functional>
#include <memory>

#include <signal.h>

#include "commands.hpp"
#include "test_hook.hpp"
#include "stylefill/base/interrupt.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/dataset/npz_export.hpp"

namespace stylefill::cli {

namespace {

struct ExportOptions {
  std::string db;
  std::string outdir;
  bool generated_only = false;
  bool force = false;
  bool portable = false;
  std::string format = "bvh";
  std::string split;
};

// Test hook (test_hook.hpp): kill-after-file:N sends SIGKILL right after the N-th clip
// is written (the BVH file into the staging folder; the npz clip into the temporary file).
std::function<void(int, int)> kill_hook() {
  if (const auto hook = test_hook_from_env({"kill-after-file"}))
    return [n = hook->count](int done, int) {
      if (done == n) ::raise(SIGKILL);
    };
  return {};
}

int run_npz(const ExportOptions& o, const corpus::Corpus& db) {
  if (o.generated_only || o.portable) {
    std::cerr << "stylefill: --generated-only and --portable apply to the BVH export; the npz export holds every "
                 "clip with its origin\n";
    return kExitUsage;
  }
  dataset::NpzOptions no;
  if (!o.split.empty()) {
    auto split = dataset::parse_split(o.split);
    if (!split.ok()) return report(split.error());
    no.split = std::move(split).value();
  }
  no.force = o.force;
  no.cancel = &interrupt_flag();
  no.progress = kill_hook();
  auto rep = dataset::export_npz(db, o.outdir, no);
  if (!rep.ok()) {
    const int code = report(rep.error());
    if (rep.error().code == ErrorCode::conflict && !o.force) std::cerr << "stylefill: pass --force to replace it\n";
    return code;
  }
  for (const std::string& w : rep->warnings) std::cerr << "stylefill: warning: " << w << "\n";
  std::cout << "exported " << rep->clips << " clips (" << rep->captured << " captured, " << rep->generated
            << " generated, " << rep->frames << " frames) to " << o.outdir << " (" << rep->bytes << " bytes, digest "
            << rep->digest << ")";
  if (!rep->folds.empty()) std::cout << "; " << rep->folds.size() << " split fold" << (rep->folds.size() == 1 ? "" : "s");
  std::cout << "\n";
  return kExitOk;
}

int run_export(const ExportOptions& o) {
  install_interrupt_handlers();
  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!db.ok()) return report(db.error());
  if (o.format == "npz") return run_npz(o, *db);
  if (!o.split.empty()) {
    std::cerr << "stylefill: --split applies to --format npz\n";
    return kExitUsage;
  }
  corpus::ExportOptions eo;
  eo.generated_only = o.generated_only;
  eo.force = o.force;
  eo.portable = o.portable;
  eo.cancel = &interrupt_flag();
  eo.progress = kill_hook();
  auto rep = corpus::export_corpus(*db, o.outdir, eo);
  if (!rep.ok()) {
    const int code = report(rep.error());
    if (rep.error().code == ErrorCode::conflict && !o.force)
      std::cerr << "stylefill: pass --force to replace an earlier export there\n";
    return code;
  }
  for (const std::string& w : rep->warnings) std::cerr << "stylefill: warning: " << w << "\n";
  std::cout << "exported " << rep->clips << " clip" << (rep->clips == 1 ? "" : "s") << " to " << o.outdir
            << " (manifest " << rep->manifest_path << ", digest " << rep->digest << ")\n";
  return kExitOk;
}

}  // namespace

void setup_export(CLI::App& app) {
  auto opts = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export", "Write the corpus as OUT/{action}/{style}/{name}.bvh plus manifest.json, or as one .npz archive");
  sub->footer("The export is written beside OUT and renamed into place in one step: OUT is either as it was\n"
              "or the complete new export, even if the export is killed. No symbolic link is followed.\n"
              "--format npz writes quaternions, root path, foot contacts, the skeleton, captured-only\n"
              "mean/std and the --split folds into one file numpy.load reads (docs/FORMATS.md).");
  sub->add_option("DB", opts->db, "Corpus file (must exist)")->required();
  sub->add_option("OUT", opts->outdir, "Folder to write into (created if missing); the file for --format npz")->required();
  sub->add_option("--format", opts->format, "bvh (default): BVH files and a manifest; npz: one NumPy archive")
      ->check(CLI::IsMember({"bvh", "npz"}));
  sub->add_option("--split", opts->split,
                  "npz only: held-out folds as index arrays: 'family' (eval's family protocol and dev/test "
                  "partition; 'family=SPEC' with eval's --families spec) or 'holdout=ACTION:STYLE,...' (one fold)");
  sub->add_flag("--generated-only", opts->generated_only, "Export only generated clips");
  sub->add_flag("--portable", opts->portable,
                 "Fold constant position channels into OFFSETs so three.js, Blender and others read the same "
                 "skeleton, and write ': . / [ ] \\' in joint names as '_' (docs/FORMATS.md)");
  sub->add_flag("--force", opts->force, "Replace an earlier stylefill export in OUTDIR as a whole (refused for other folders)");
  sub->callback([opts] { set_exit_code(run_export(*opts)); });
}

}  // namespace stylefill::cli
