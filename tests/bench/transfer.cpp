// Benchmark (not a test): frames/s of each transfer method on a corpus, stylizing
// every clip of the actions that have only the neutral style, in one style.
// usage: bench_transfer DB [STYLE] [THREADS] [RUNS] [VARIANT]
// VARIANT: run only the variants whose label contains it, or is it with a leading '='
// (for a profile of one).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>
#include <string>

#include "bench_support.hpp"
#include "stylefill/transfer/pipeline.hpp"

using namespace stylefill;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DB [STYLE] [THREADS] [RUNS] [VARIANT]\n", argv[0]);
    return 2;
  }
  const std::string style = argc > 2 ? argv[2] : "angry";
  const int threads = argc > 3 ? std::atoi(argv[3]) : omp_get_max_threads();
  const int runs = argc > 4 ? std::atoi(argv[4]) : 3;
  const std::string only = argc > 5 ? argv[5] : "";
  omp_set_num_threads(threads);
  auto bc = bench::open_bench_corpus(argv[1]);
  if (!bc) return 1;
  const auto& corpus = bc->corpus;
  const std::string& neutral = bc->neutral;
  const auto* lib = &bc->library;
  // Targets: neutral clips of actions that have no other style.
  const std::vector<std::int64_t>& targets = bc->neutral_only;
  long long frames = 0;
  for (const auto& c : *lib)
    if (std::find(targets.begin(), targets.end(), c.id) != targets.end()) frames += c.motion->frame_count;
  std::vector<motion::Animation> anims;
  for (auto id : targets) anims.push_back(*corpus->load_animation(id));
  std::printf("corpus %s, style %s, %zu target clips, %lld frames, %d threads, %d runs (median)\n", argv[1],
              style.c_str(), targets.size(), frames, threads, runs);
  std::printf("build: %s, compiler %s\n",
#ifdef NDEBUG
              "release (NDEBUG)",
#else
              "debug",
#endif
              __VERSION__);
  // The shipped settings of each method (windowed: one 2 s window, the blend), and the
  // windowed variants the README compares: the nearest window (with and without temporal
  // smoothing) and the paper's windows.
  struct Variant {
    std::string label;
    transfer::TransferSettings st;
  };
  std::vector<Variant> variants;
  for (transfer::Method method : {transfer::Method::core, transfer::Method::windowed, transfer::Method::generalized,
                                  transfer::Method::segmented}) {
    transfer::TransferSettings st;
    st.method = method;
    variants.push_back({transfer::to_string(method), st});
  }
  {
    transfer::TransferSettings st;
    st.method = transfer::Method::windowed;
    st.window_selection = transfer::WindowSelection::nearest;
    variants.push_back({"windowed, nearest window, 2 s", st});
    st.delta_smoothing_seconds = 0;
    variants.push_back({"windowed, nearest, no smoothing, 2 s", st});
    st.delta_smoothing_seconds = 0.5;
    st.window_selection = transfer::WindowSelection::blend;
    st.window_seconds = transfer::paper_window_seconds();
    variants.push_back({"windowed, paper windows", st});
  }
  for (const Variant& v : variants) {
    if (only.starts_with('=') ? v.label != only.substr(1) : v.label.find(only) == std::string::npos) continue;
    const transfer::TransferSettings& st = v.st;
    std::vector<double> t_db, t_run;
    for (int r = 0; r < runs; ++r) {
      const auto a = Clock::now();
      spectral::FftPlans plans;
      auto db = transfer::StyleDb::build(*lib, neutral, style, st, plans);
      if (!db.ok()) {
        std::fprintf(stderr, "%s\n", db.error().to_string().c_str());
        return 1;
      }
      for (const auto& an : anims) plans.prepare(an.frame_count);
      std::vector<std::unique_ptr<transfer::Workspace>> ws;
      for (int t = 0; t < threads; ++t) ws.push_back(std::make_unique<transfer::Workspace>(**db, plans, st));
      const auto b = Clock::now();
      int failures = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : failures)
      for (int i = 0; i < static_cast<int>(anims.size()); ++i)
        failures += transfer::stylize_clip(anims[i], **db, st, plans, *ws[omp_get_thread_num()]).ok() ? 0 : 1;
      const auto c = Clock::now();
      if (failures) return 1;
      t_db.push_back(std::chrono::duration<double>(b - a).count());
      t_run.push_back(std::chrono::duration<double>(c - b).count());
    }
    std::sort(t_db.begin(), t_db.end());
    std::sort(t_run.begin(), t_run.end());
    const double db_s = t_db[t_db.size() / 2], run_s = t_run[t_run.size() / 2];
    std::printf("%-24s style db %.3f s, stylize %.3f s: %.0f frames/s (%.0f frames/s with the db build)\n",
                v.label.c_str(), db_s, run_s, frames / run_s, frames / (run_s + db_s));
  }
  return 0;
}
