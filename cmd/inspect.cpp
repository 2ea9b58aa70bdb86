// stylefill inspect DB CLIP_ID [--json] : one clip's labels, skeleton, timing and origin.
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "stylefill/corpus/corpus.hpp"

namespace stylefill::cli {

namespace {

struct InspectOptions {
  std::string db;
  std::int64_t clip_id = 0;
  bool json = false;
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

int run_inspect(const InspectOptions& o) {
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
  sub->callback([opts] { set_exit_code(run_inspect(*opts)); });
}

}  // namespace stylefill::cli
