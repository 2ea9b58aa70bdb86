// stylefill export DB OUTDIR : writes OUTDIR/{action}/{style}/{name}.bvh and manifest.json.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "stylefill/base/interrupt.hpp"
#include "stylefill/corpus/export.hpp"

namespace stylefill::cli {

namespace {

struct ExportOptions {
  std::string db;
  std::string outdir;
  bool generated_only = false;
  bool force = false;
};

int run_export(const ExportOptions& o) {
  install_interrupt_handlers();
  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!db.ok()) return report(db.error());
  corpus::ExportOptions eo;
  eo.generated_only = o.generated_only;
  eo.force = o.force;
  eo.cancel = &interrupt_flag();
  auto rep = corpus::export_corpus(*db, o.outdir, eo);
  if (!rep.ok()) {
    const int code = report(rep.error());
    if (rep.error().code == ErrorCode::conflict) std::cerr << "stylefill: pass --force to write into it\n";
    return code;
  }
  std::cout << "exported " << rep->clips << " clip" << (rep->clips == 1 ? "" : "s") << " to " << o.outdir
            << " (manifest " << rep->manifest_path << ", digest " << rep->digest << ")\n";
  return kExitOk;
}

}  // namespace

void setup_export(CLI::App& app) {
  auto opts = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand("export", "Write the corpus as OUTDIR/{action}/{style}/{name}.bvh plus manifest.json");
  sub->footer("The manifest is written last: a folder without manifest.json is an incomplete export.\n"
              "Nothing is written outside OUTDIR, and no symbolic link inside it is followed.");
  sub->add_option("DB", opts->db, "Corpus file (must exist)")->required();
  sub->add_option("OUTDIR", opts->outdir, "Folder to write into (created if missing)")->required();
  sub->add_flag("--generated-only", opts->generated_only, "Export only generated clips");
  sub->add_flag("--force", opts->force, "Write into a non-empty OUTDIR, replacing files of the same name");
  sub->callback([opts] { set_exit_code(run_export(*opts)); });
}

}  // namespace stylefill::cli
