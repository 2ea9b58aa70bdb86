// stylefill merge: write the clips of a complete set of shards into the corpus.
#include <iostream>

#include "commands.hpp"
#include "stylefill/enhance/merge.hpp"

namespace stylefill::cli {

namespace {

struct MergeOptions {
  std::string db;
  std::vector<std::string> shards;
};

int run_merge(const MergeOptions& o) {
  auto corpus = corpus::Corpus::open(o.db, corpus::OpenMode::read_write);
  if (!corpus.ok()) return report(corpus.error());
  auto r = enhance::merge_shards(*corpus, o.shards);
  if (!r.ok()) return report(r.error());
  if (r->already_merged) {
    std::cout << "already merged: a job of this corpus merged this set of shards before; nothing written\n";
    return kExitOk;
  }
  if (r->job_id == 0) {
    std::cout << "nothing to merge: the shards hold no work; nothing written\n";
    return kExitOk;
  }
  std::cout << "job " << r->job_id << ": merged " << r->shards << " shards, wrote " << r->clips_written << " clips ("
            << r->frames_written << " frames)";
  if (r->clips_replaced) std::cout << ", replaced " << r->clips_replaced << " generated clips";
  std::cout << " in " << r->seconds << " s\n";
  return kExitOk;
}

}  // namespace

void setup_merge(CLI::App& app) {
  auto o = std::make_shared<MergeOptions>();
  CLI::App* sub = app.add_subcommand("merge", "Write the clips of every shard of a sharded enhance into the corpus");
  sub->add_option("db", o->db, "Corpus database (the one the shards read)")->required();
  sub->add_option("shards", o->shards, "Every shard file of the set (enhance --shard K/N --output FILE)")->required();
  sub->callback([o] { set_exit_code(run_merge(*o)); });
}

}  // namespace stylefill::cli
