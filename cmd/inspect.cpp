// stylefill inspect DB CLIP_ID [--json] [--explain [--threads N]] : one clip's labels,
// skeleton, timing and origin; --explain recomputes a generated clip's complete list
// of used clips and checks it against its provenance (exit 1 on a mismatch).
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "stylefill/corpus/corpus.hpp"
#include "stylefill/enhance/explain.hpp"

namespace stylefill::cli {

namespace {

struct InspectOptions {
  std::string db;
  std::int64_t clip_id = 0;
  bool json = false;
  bool explain = false;
  int threads = 0;
};

nlohmann::ordered_json to_json(const corpus::ClipRecord& r, const corpus::SkeletonRecord& sk,
                               const std::optional<nlohmann::json>& provenance) {
  nlohmann::ordered_json j;
  j["id"] = r.id;
  j["name"] = r.name;
  j["action"] = r.action;
  j["style"] = r.style;
  j["take"] = r.take;
  j["origin"] = std::string(corpus::origin_name(r.origin));
  j["skeleton"] = {{"id", sk.id}, {"hash", sk.hash}, {"joints", sk.joint_count}, {"channels", sk.channel_count}};
  j["frame_count"] = r.frame_count;
  j["frame_time"] = r.frame_time;
  j["fps"] = r.fps;
  j["duration"] = r.duration();
  j["content_hash"] = r.hash;
  j["source_path"] = r.source_path ? nlohmann::ordered_json(*r.source_path) : nlohmann::ordered_json();
  j["created_at"] = r.created_at;
  j["job_id"] = r.job_id ? nlohmann::ordered_json(*r.job_id) : nlohmann::ordered_json();
  j["provenance"] = provenance ? nlohmann::ordered_json(*provenance) : nlohmann::ordered_json();
  return j;
}

void print_human(const corpus::ClipRecord& r, const corpus::SkeletonRecord& sk,
                 const std::optional<nlohmann::json>& provenance) {
  char timing[160];
  std::snprintf(timing, sizeof timing, "%d frames at %.6g fps (%.3f s; frame time %.9g s)", r.frame_count, r.fps,
                r.duration(), r.frame_time);
  std::cout << "clip " << r.id << ": " << r.name << '\n'
            << "  action      " << r.action << '\n'
            << "  style       " << r.style << '\n'
            << "  take        " << r.take << '\n'
            << "  origin      " << corpus::origin_name(r.origin) << '\n'
            << "  skeleton    " << sk.id << ": " << sk.joint_count << " joints, " << sk.channel_count
            << " channels, hash " << sk.hash << '\n'
            << "  frames      " << timing << '\n'
            << "  hash        " << r.hash << '\n'
            << "  source      " << r.source_path.value_or("-") << '\n'
            << "  created     " << r.created_at << '\n'
            << "  job         " << (r.job_id ? std::to_string(*r.job_id) : std::string("-")) << '\n'
            << "  provenance  " << (provenance ? provenance->dump(2) : std::string("-")) << '\n';
}

const char* verdict(bool ok) { return ok ? "matches" : "DIFFERS"; }

void print_explanation(const enhance::Explanation& e) {
  const nlohmann::json& u = e.uses;
  std::printf("clip %lld (%s), made from clip %lld: %d clips with a share; its provenance (version %d) lists %d\n",
              static_cast<long long>(e.clip), e.name.c_str(), static_cast<long long>(e.derived_from), u["count"].get<int>(),
              e.version, e.stored_listed);
  std::printf("  content hash  %s\n  uses digest   %s (%s)\n  listed clips  %s\n", verdict(e.hash_matches),
              verdict(e.digest_matches), u["digest"].get<std::string>().c_str(), verdict(e.listed_matches));
  std::printf("  %-8s %-18s %-12s %-12s %s\n", "id", "role", "action", "style", "share  name");
  for (const auto& x : e.used)
    std::printf("  %-8lld %-18s %-12s %-12s %.9g  %s\n", static_cast<long long>(x["id"].get<std::int64_t>()),
                x["role"].get<std::string>().c_str(), x["action"].get<std::string>().c_str(),
                x["style"].get<std::string>().c_str(), x["share"].get<double>(), x["name"].get<std::string>().c_str());
}

nlohmann::ordered_json explanation_json(const enhance::Explanation& e) {
  nlohmann::ordered_json j;
  j["clip"] = e.clip;
  j["derived_from"] = e.derived_from;
  j["schema_version"] = e.version;
  j["stored_listed"] = e.stored_listed;
  j["matches"] = e.ok();
  j["content_hash_matches"] = e.hash_matches;
  j["digest_matches"] = e.digest_matches;
  j["listed_matches"] = e.listed_matches;
  j["uses"] = e.uses;
  j["used"] = e.used;
  return j;
}

int run_explain(const InspectOptions& o) {
  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!db.ok()) return report(db.error());
  auto e = enhance::explain_clip(*db, o.clip_id, o.threads);
  if (!e.ok()) return report(e.error());
  if (o.json)
    std::cout << explanation_json(*e).dump(2) << '\n';
  else
    print_explanation(*e);
  if (e->ok()) return kExitOk;
  std::cerr << "stylefill: " << o.db << ": clip " << o.clip_id
            << ": the recomputed fill does not match its provenance (damaged, or made by another build)\n";
  return kExitFailure;
}

int run_inspect(const InspectOptions& o) {
  if (o.explain) return run_explain(o);
  auto db = corpus::Corpus::open(o.db, corpus::OpenMode::read_only);
  if (!db.ok()) return report(db.error());
  auto rec = db->clip(o.clip_id);
  if (!rec.ok()) return report(rec.error());
  auto sk = db->skeleton(rec->skeleton_id);
  if (!sk.ok()) return report(sk.error());
  auto prov = db->provenance(o.clip_id);
  if (!prov.ok()) return report(prov.error());
  // Loading checks the stored frames against the content hash.
  if (auto anim = db->load_animation(o.clip_id); !anim.ok()) return report(anim.error());
  if (o.json)
    std::cout << to_json(*rec, *sk, *prov).dump(2) << '\n';
  else
    print_human(*rec, *sk, *prov);
  return kExitOk;
}

}  // namespace

void setup_inspect(CLI::App& app) {
  auto opts = std::make_shared<InspectOptions>();
  CLI::App* sub = app.add_subcommand("inspect", "Show one clip: labels, skeleton, frames, origin, hash, provenance");
  sub->add_option("DB", opts->db, "Corpus file (must exist)")->required();
  sub->add_option("CLIP_ID", opts->clip_id, "Clip id (listed by import -v and in an export's manifest.json)")->required();
  sub->add_flag("--json", opts->json, "Print the clip as one JSON object");
  sub->add_flag("--explain", opts->explain,
                "A generated clip: recompute every clip it used with its share, and check them against its provenance "
                "(exit 1 when they differ)");
  sub->add_option("--threads", opts->threads, "Worker threads for --explain (0: OpenMP's default)")
      ->check(CLI::NonNegativeNumber)
      ->needs("--explain");
  sub->callback([opts] { set_exit_code(run_inspect(*opts)); });
}

}  // namespace stylefill::cli
