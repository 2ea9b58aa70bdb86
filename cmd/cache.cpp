// stylefill cache DB [--stats] [--clear] [--json] : what the corpus's analysis cache
// holds, and dropping it. The cache is derived data (library/analysis_cache.hpp): a
// fill recomputes what is missing and writes the same bytes.
#include <iostream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "stylefill/corpus/lock.hpp"
#include "stylefill/library/analysis_cache.hpp"

namespace stylefill::cli {

namespace {

struct CacheOptions {
  std::string db;
  bool stats = false, clear = false, json = false;
};

void print_stats(const library::CacheStats& s, bool cleared, bool json) {
  if (json) {
    nlohmann::ordered_json j;
    j["cleared"] = cleared;
    j["captured_clips"] = s.captured_clips;
    j["dofs"] = {{"rows", s.dofs_rows}, {"bytes", s.dofs_bytes}};
    j["references"] = {{"rows", s.reference_rows}, {"bytes", s.reference_bytes}};
    std::cout << j.dump(2) << '\n';
    return;
  }
  if (cleared) std::cout << "cleared the analysis cache\n";
  std::cout << "analysis cache: DOFs of " << s.dofs_rows << " of " << s.captured_clips << " captured clips ("
            << s.dofs_bytes << " bytes); rotation-reference sums of " << s.reference_rows << " skeleton topologies ("
            << s.reference_bytes << " bytes)\n";
}

int run_cache(const CacheOptions& o) {
  auto corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!corpus.ok()) return report(corpus.error());
  std::optional<corpus::WriterLock> lock;
  if (o.clear && !corpus->has_analysis_cache()) {  // a version 1 file has no cache to drop: left as it is
    std::cout << "no analysis cache to clear: the corpus is schema version " << corpus->schema_version()
              << " (a fill upgrades it)\n";
    return kExitOk;
  }
  if (o.clear) {
    // A fill holds the lock while it writes the cache: clear between fills, not under one.
    auto held = corpus::WriterLock::acquire(o.db, "cache --clear");
    if (!held.ok()) return report(held.error());
    lock.emplace(std::move(held).value());
    corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_write);
    if (!corpus.ok()) return report(corpus.error());
    if (Status st = library::clear_cache(*corpus); !st.ok()) return report(st.error());
  }
  if (o.clear && !o.stats && !o.json) {
    std::cout << "cleared the analysis cache\n";
    return kExitOk;
  }
  auto stats = library::cache_stats(*corpus);
  if (!stats.ok()) return report(stats.error());
  print_stats(*stats, o.clear, o.json);
  return kExitOk;
}

}  // namespace

void setup_cache(CLI::App& app) {
  auto o = std::make_shared<CacheOptions>();
  CLI::App* sub = app.add_subcommand(
      "cache", "Show (--stats, the default) or drop (--clear) the corpus's analysis cache, which fills reuse");
  sub->add_option("db", o->db, "Corpus database")->required();
  sub->add_flag("--stats", o->stats, "What the cache holds (the default without --clear)");
  sub->add_flag("--clear", o->clear, "Drop every cached row; the next fill recomputes them (same bytes)");
  sub->add_flag("--json", o->json, "Print the figures as JSON");
  sub->callback([o] { set_exit_code(run_cache(*o)); });
}

}  // namespace stylefill::cli
