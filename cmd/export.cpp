// stylefill export DB OUTDIR : writes OUTDIR/{action}/{style}/{name}.bvh and manifest.json.
#include <iostream>
#include <memory>

#include <signal.h>

#include "commands.hpp"
#include "test_hook.hpp"
#include "stylefill/base/interrupt.hpp"
#include "stylefill/corpus/export.hpp"

namespace stylefill::cli {

namespace {

struct ExportOptions {
  std::string db;
  std::string outdir;
  bool generated_only = false;
  bool force = false;
  bool portable = false;
};

int run_export(const ExportOptions& o) {
  install_interrupt_handlers();
  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!db.ok()) return report(db.error());
  corpus::ExportOptions eo;
  eo.generated_only = o.generated_only;
  eo.force = o.force;
  eo.portable = o.portable;
  eo.cancel = &interrupt_flag();
  // Test hook (test_hook.hpp): kill-after-file:N sends SIGKILL right after the N-th
  // clip file is written into the staging folder (N = the clip count: before the
  // manifest and the rename).
  if (const auto hook = test_hook_from_env({"kill-after-file"})) {
    eo.progress = [n = hook->count](int done, int) {
      if (done == n) ::raise(SIGKILL);
    };
  }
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
  CLI::App* sub = app.add_subcommand("export", "Write the corpus as OUTDIR/{action}/{style}/{name}.bvh plus manifest.json");
  sub->footer("The export is written beside OUTDIR and renamed into place in one step: OUTDIR is either\n"
              "as it was or the complete new export, even if the export is killed. No symbolic link is followed.");
  sub->add_option("DB", opts->db, "Corpus file (must exist)")->required();
  sub->add_option("OUTDIR", opts->outdir, "Folder to write into (created if missing)")->required();
  sub->add_flag("--generated-only", opts->generated_only, "Export only generated clips");
  sub->add_flag("--portable", opts->portable,
                 "Fold constant position channels into OFFSETs so three.js, Blender and others read the same "
                 "skeleton (docs/FORMATS.md)");
  sub->add_flag("--force", opts->force, "Replace an earlier stylefill export in OUTDIR as a whole (refused for other folders)");
  sub->callback([opts] { set_exit_code(run_export(*opts)); });
}

}  // namespace stylefill::cli
