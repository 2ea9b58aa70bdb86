// Benchmark (not a test): how well motion::change_points finds the join of two actions
// and leaves single actions whole, on clips no evaluation uses: the neutral clips of
// the actions that have no other style (Bandai-1: call, kick, punch, respond, slash;
// dance-short, one 63 s dance of many moves, is left out as ambiguous). Every clip
// alone (truth: one segment) and every ordered pair of clips of two actions joined
// with a 0.2 s crossfade (truth: one change point within 0.5 s of the join), for a
// grid of thresholds and shortest segments. Prints the best split's explained share
// of every clip too; * marks the shipped settings.
// usage: bench_segments DB
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>

#include "bench_support.hpp"
#include "stylefill/motion/segments.hpp"
#include "stylefill/motion/splice.hpp"

using namespace stylefill;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DB\n", argv[0]);
    return 2;
  }
  auto bc = bench::open_bench_corpus(argv[1]);
  if (!bc) return 1;
  struct Clip {
    std::string action, name;
    motion::Animation anim;
    motion::RotationReferencePtr reference;
  };
  std::vector<Clip> clips;
  for (const auto& c : bc->library)
    if (std::find(bc->neutral_only.begin(), bc->neutral_only.end(), c.id) != bc->neutral_only.end() && c.action != "dance-short")
      clips.push_back({c.action, c.name, *bc->corpus->load_animation(c.id), c.motion->reference});
  const motion::MotionSettings ms;
  const double fps = 1.0 / clips.front().anim.frame_time;
  const int crossfade = static_cast<int>(std::lround(0.2 * fps));

  struct Case {
    std::string label;
    motion::Motion m;
    int join = -1;  // -1: a single action
  };
  std::vector<Case> cases;
  for (const Clip& c : clips) cases.push_back({c.name, *motion::decompose(c.anim, ms, c.reference), -1});
  for (const Clip& a : clips)
    for (const Clip& b : clips) {
      if (a.action == b.action) continue;
      auto joined = motion::splice(a.anim, b.anim, crossfade);
      if (!joined.ok()) return 1;
      cases.push_back({a.name + " > " + b.name, *motion::decompose(*joined, ms, a.reference),
                       a.anim.frame_count - crossfade / 2});
    }
  std::printf("%zu neutral clips of actions with no other style: %zu singles, %zu joins (crossfade %d frames, %.0f fps)\n",
              clips.size(), clips.size(), cases.size() - clips.size(), crossfade, fps);

  for (int speed = 0; speed < 2; ++speed)
  for (double min_s : {0.5, 1.0, 1.5}) {
    const int min_frames = static_cast<int>(std::ceil(min_s * fps - 1e-9));
    motion::SegmentSettings fs;
    fs.use_speed = speed == 1;
    std::vector<motion::SegmentFeatures> feats;
    for (const Case& c : cases) feats.push_back(motion::segment_features(c.m, fs));
    std::printf("\n%s", speed ? "pose and speed" : "pose only");
    std::printf("\nshortest segment %.1f s: best split's explained share\n", min_s);
    for (std::size_t i = 0; i < cases.size(); ++i)
      if (cases[i].join < 0)
        std::printf("  single %-40s %.3f\n", cases[i].label.c_str(), motion::best_split(feats[i], 0, feats[i].frames, min_frames).explained);
    double lo = 1, mean = 0;
    int n = 0;
    for (std::size_t i = 0; i < cases.size(); ++i)
      if (cases[i].join >= 0) {
        const double e = motion::best_split(feats[i], 0, feats[i].frames, min_frames).explained;
        lo = std::min(lo, e), mean += e, ++n;
      }
    std::printf("  joins: min %.3f, mean %.3f\n", lo, mean / n);
    std::printf("  threshold  singles whole  joins found (one point, within 0.5 s)  (a point within 0.5 s)  points per single  per join\n");
    for (double th : {0.05, 0.1, 0.2, 0.3, 0.4, 0.5}) {
      motion::SegmentSettings s;
      s.threshold = th;
      s.min_seconds = min_s;
      s.use_speed = fs.use_speed;
      int whole = 0, found = 0, near = 0, singles = 0, joins = 0;
      double pts_single = 0, pts_join = 0;
      for (const Case& c : cases) {
        const auto pts = motion::change_points(c.m, s);
        if (c.join < 0) {
          ++singles, whole += pts.empty(), pts_single += pts.size();
        } else {
          ++joins, pts_join += pts.size();
          found += pts.size() == 1 && std::abs(pts[0] - c.join) <= 0.5 * fps;
          for (int p : pts)
            if (std::abs(p - c.join) <= 0.5 * fps) {
              ++near;
              break;
            }
        }
      }
      const motion::SegmentSettings shipped;
      const bool is_default = th == shipped.threshold && min_s == shipped.min_seconds && s.use_speed == shipped.use_speed;
      std::printf("%c %.2f       %d/%d           %2d/%d                                  %2d/%d                   %.2f               %.2f\n",
                  is_default ? '*' : ' ', th, whole, singles, found, joins, near, joins, pts_single / singles, pts_join / joins);
    }
  }
  return 0;
}
