// stylefill report DB -o report.html : one self-contained HTML page to look at a corpus
// (coverage grid, stick-figure clip viewer, provenance, optional evaluation).
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/base/fs.hpp"
#include "stylefill/report/html.hpp"
#include "stylefill/report/model.hpp"

namespace stylefill::cli {

namespace {

struct ReportOptions {
  std::string db;
  std::string output;
  std::string cells;  // "ACTION:STYLE,..." or ""
  std::string eval_dir;
  double max_fps = 30;
};

int run_report(const ReportOptions& o) {
  report::ReportOptions ro;
  ro.eval_dir = o.eval_dir;
  ro.max_fps = o.max_fps;
  if (!o.cells.empty()) {
    auto cells = parse_cell_list(o.cells, "--cells");
    if (!cells.ok()) return report(cells.error());
    ro.cells = *cells;
  }
  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!db.ok()) return report(db.error());
  auto data = report::build_report(*db, ro);
  if (!data.ok()) return report(data.error());
  const std::string page = report::render_html(*data);
  if (auto st = write_file_atomic(o.output, page); !st.ok()) return report(st.error());
  char size[32];
  std::snprintf(size, sizeof size, "%.1f MiB", static_cast<double>(page.size()) / (1024.0 * 1024.0));
  std::cout << "wrote " << o.output << " (" << size << "): " << (*data)["cells"].size() << " cells, "
            << (*data)["clips"].size() << " clips embedded"
            << ((*data)["eval"].is_null() ? "" : ", evaluation included") << "\n";
  return kExitOk;
}

}  // namespace

void setup_report(CLI::App& app) {
  auto opts = std::make_shared<ReportOptions>();
  CLI::App* sub = app.add_subcommand("report", "Write one self-contained HTML page showing the corpus and its filled cells");
  sub->footer("The page needs no network: open it in any current browser. Click a grid cell to play its clips\n"
              "next to the neutral input and a real example of the style.");
  sub->add_option("DB", opts->db, "Corpus file (must exist)")->required();
  sub->add_option("-o,--output", opts->output, "HTML file to write (replaced atomically)")->required();
  sub->add_option("--cells", opts->cells,
                  "Embed only these cells' clips (ACTION:STYLE,...), with their inputs and style examples; "
                  "the grid always shows every cell");
  sub->add_option("--eval", opts->eval_dir, "A `stylefill eval --report` folder to include")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--max-fps", opts->max_fps, "Display frame rate: faster clips keep every k-th frame")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->callback([opts] { set_exit_code(run_report(*opts)); });
}

}  // namespace stylefill::cli
