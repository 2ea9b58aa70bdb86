// stylefill verify DB [--json] [--threads N] : SQLite's full integrity check and every
// clip's frames against its content hash (corpus/verify.hpp). Exit 0 when both hold,
// 1 naming what is damaged. Read-only: it runs beside a fill.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "stylefill/corpus/verify.hpp"

namespace stylefill::cli {

namespace {

struct VerifyOptions {
  std::string db;
  int threads = 0;
  bool json = false;
};

int run_verify(const VerifyOptions& o) {
  auto corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!corpus.ok()) return report(corpus.error());
  auto r = corpus::verify(*corpus, o.threads);
  if (!r.ok()) return report(r.error());
  if (o.json) {
    nlohmann::ordered_json j;
    j["ok"] = r->ok();
    j["clips"] = r->clips;
    j["frames"] = r->frames;
    j["integrity"] = r->integrity;
    if (!r->listing_error.empty()) j["listing_error"] = r->listing_error;
    j["damaged"] = nlohmann::json::array();
    for (const auto& d : r->damaged) j["damaged"].push_back({{"id", d.id}, {"name", d.name}, {"reason", d.reason}});
    std::cout << j.dump(2) << '\n';
  } else {
    for (const auto& line : r->integrity) std::cerr << "stylefill: " << o.db << ": integrity check: " << line << '\n';
    if (!r->listing_error.empty())
      std::cerr << "stylefill: " << o.db << ": cannot list the clips, so none was checked: " << r->listing_error << '\n';
    for (const auto& d : r->damaged)
      std::cerr << "stylefill: " << o.db << ": clip " << d.id << " (" << d.name << "): " << d.reason << '\n';
    std::cout << (r->ok() ? "verified " : "checked ") << r->clips << " clips (" << r->frames << " frames): "
              << (r->ok() ? "the file and every clip's frames are intact"
                          : std::to_string(r->damaged.size()) + " damaged clips, " +
                                std::to_string(r->integrity.size()) + " integrity findings")
              << '\n';
  }
  return r->ok() ? kExitOk : kExitFailure;
}

}  // namespace

void setup_verify(CLI::App& app) {
  auto o = std::make_shared<VerifyOptions>();
  CLI::App* sub = app.add_subcommand(
      "verify", "Check the whole corpus: SQLite's integrity check and every clip's frames against its content hash");
  sub->add_option("db", o->db, "Corpus database")->required();
  sub->add_option("--threads", o->threads, "Hashing threads (default: all cores)")->check(CLI::Range(1, 256));
  sub->add_flag("--json", o->json, "Print the findings as JSON");
  sub->callback([o] { set_exit_code(run_verify(*o)); });
}

}  // namespace stylefill::cli
