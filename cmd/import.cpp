// stylefill import DB PATH... : adds BVH files to a corpus (creating it), labelled by
// a file-name template or a CSV, one transaction per file (or one for all, --strict).
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "stylefill/base/interrupt.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/corpus/importer.hpp"
#include "stylefill/corpus/lock.hpp"
#include "stylefill/library/import_references.hpp"

namespace stylefill::cli {

namespace {

struct ImportOptions {
  std::string db;
  std::vector<std::string> paths;
  std::string name_template;
  std::string labels_csv;
  std::string neutral;
  bool force = false;
  bool replace = false;
  bool strict = false;
  bool verbose = false;
};

// A one-line progress bar on stderr, redrawn in place; only for a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  ~ProgressBar() {
    if (drawn_) std::cerr << "\r\033[K" << std::flush;
  }
  void update(std::size_t done, std::size_t total) {
    if (!enabled_ || total == 0) return;
    constexpr std::size_t width = 30;
    const std::size_t fill = done * width / total;
    std::cerr << "\r[" << std::string(fill, '#') << std::string(width - fill, ' ') << "] " << done << '/' << total
              << " files" << std::flush;
    drawn_ = true;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
};

int run_import(const ImportOptions& o) {
  install_interrupt_handlers();
  auto labeler = !o.labels_csv.empty() ? corpus::Labeler::from_csv_file(o.labels_csv)
                                       : corpus::Labeler::from_template(
                                             o.name_template.empty() ? corpus::kDefaultNameTemplate : o.name_template);
  if (!labeler.ok()) return report(labeler.error());
  auto files = corpus::collect_bvh_files(o.paths);
  if (!files.ok()) return report(files.error());
  if (!o.neutral.empty())  // checked before the corpus file is created or opened
    if (auto neutral = normalize_label(o.neutral, "neutral style", "--neutral"); !neutral.ok())
      return report(neutral.error());

  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::create);
  if (!db.ok()) return report(db.error());
  // One writer at a time: an enhance (or another import) running on this corpus makes
  // this import stop here, before it changes anything.
  auto lock = corpus::WriterLock::acquire(o.db, "import");
  if (!lock.ok()) return report(lock.error());
  const auto current = db->neutral_style();
  if (!current.ok()) return report(current.error());
  if (!o.neutral.empty() || !current->has_value()) {
    const std::string neutral = o.neutral.empty() ? std::string(corpus::kDefaultNeutralStyle) : o.neutral;
    if (Status st = db->set_neutral_style(neutral, o.force); !st.ok()) {
      const int code = report(st.error());
      if (st.error().code == ErrorCode::conflict) std::cerr << "stylefill: pass --force to change it\n";
      return code;
    }
  }

  // The analysis cache's rotation-reference sums, extended with every clip stored, so
  // the next fill reads no clip for them.
  // They are derived data: a failure to read or write them is a warning, and the next
  // fill computes them.
  auto references = library::ImportReferences::begin(*db);
  if (!references.ok()) {
    std::cerr << "stylefill: warning: the analysis cache's rotation-reference sums are not kept by this import "
                 "(the next fill computes them): "
              << references.error().to_string() << '\n';
    references = library::ImportReferences::none();
  }
  const auto rep = [&] {
    ProgressBar bar(::isatty(STDERR_FILENO) == 1);  // cleared when this scope ends
    corpus::ImportOptions io;
    io.strict = o.strict;
    io.replace = o.replace;
    io.cancel = &interrupt_flag();
    io.progress = [&bar](std::size_t done, std::size_t total) { bar.update(done, total); };
    io.stored = [&](const corpus::InsertOutcome& c, const corpus::ClipLabels& l, const motion::Animation& a) {
      references->add(c, l, a);
    };
    return corpus::import_files(*db, *files, *labeler, io);
  }();
  if (!rep.ok()) return report(rep.error());
  // The clips stored are committed; the sums are written after them.
  if (auto added = references->finish(*db); !added.ok())
    std::cerr << "stylefill: warning: the clips are stored, but the analysis cache's rotation-reference sums are "
                 "not (the next fill computes them): "
              << added.error().to_string() << '\n';
  for (const corpus::FileResult& f : rep->files) {
    if (f.error) report(*f.error);
    if (!o.verbose) continue;
    if (f.status == corpus::FileStatus::imported)
      std::cout << f.file << ": imported as clip " << f.clip_id
                << (f.replaced ? ", replacing clip " + std::to_string(f.replaced) : std::string()) << '\n';
    if (f.status == corpus::FileStatus::duplicate)
      std::cout << f.file << ": skipped, duplicate of clip " << f.clip_id << " (same content hash)\n";
  }
  std::cout << "imported " << rep->imported;
  if (o.replace) std::cout << " (" << rep->replaced << " replacing stored clips)";
  std::cout << ", skipped " << rep->skipped << " (already present), rejected "
            << rep->rejected << '\n';
  if (o.strict && rep->rejected > 0)
    std::cerr << "stylefill: --strict: nothing was imported because " << rep->rejected << " file"
              << (rep->rejected == 1 ? " was" : "s were") << " rejected\n";
  if (rep->interrupted) {
    std::cerr << "stylefill: interrupted" << (o.strict ? "; nothing was imported\n" : "; the remaining files were not imported\n");
    return kExitInterrupted;
  }
  return rep->rejected > 0 ? kExitFailure : kExitOk;
}

}  // namespace

void setup_import(CLI::App& app) {
  auto opts = std::make_shared<ImportOptions>();
  CLI::App* sub = app.add_subcommand("import", "Add BVH files to a corpus (created if missing)");
  sub->footer(
      "Each file is stored in its own transaction: a bad file is reported and skipped, the rest go in, and the\n"
      "exit code is 1. With --strict nothing is stored unless every file is good. Files whose content is already\n"
      "in the corpus are skipped. Labels are lower-cased and must match [a-z0-9][a-z0-9_-]*.");
  sub->add_option("DB", opts->db, "Corpus file (SQLite), created if missing")->required();
  sub->add_option("PATH", opts->paths, "BVH files, or folders searched recursively for *.bvh")
      ->required()
      ->check(CLI::ExistingPath);
  auto* tmpl = sub->add_option("--name-template", opts->name_template,
                               "File-name template with {action}, {style}, optional {take} and * (default: " +
                                   std::string(corpus::kDefaultNameTemplate) + ")");
  auto* csv = sub->add_option("--labels", opts->labels_csv,
                              "CSV with a header path,action,style[,take]; paths relative to the CSV's folder")
                  ->check(CLI::ExistingFile);
  tmpl->excludes(csv);
  sub->add_option("--neutral", opts->neutral,
                  "The corpus's neutral style, stored once (default '" + std::string(corpus::kDefaultNeutralStyle) + "')");
  sub->add_flag("--force", opts->force, "Allow changing the neutral style of an existing corpus");
  sub->add_flag("--replace", opts->replace,
                "A file whose action, style and take are a stored captured clip with other content replaces it (the "
                "fills that read it become stale: see plan and enhance --refresh)");
  sub->add_flag("--strict", opts->strict, "Import nothing if any file is rejected");
  sub->add_flag("-v,--verbose", opts->verbose, "Print one line per imported or skipped file");
  sub->callback([opts] { set_exit_code(run_import(*opts)); });
}

}  // namespace stylefill::cli
