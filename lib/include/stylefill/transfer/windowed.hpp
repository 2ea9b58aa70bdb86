#pragma once
// Windowed (§3.2) and generalized (§3.3, Eq. 8) transfer of one target clip with a
// StyleDb. For every frame and every window scale: analyse the target's window,
// find neutral windows by skeletal power (every pair's nearest, or the k nearest of
// any pair: WindowSelection), take their style differences, apply Eq. 5 (windowed) or Eq. 8 (generalized), and keep only the
// window's centre sample, g'[t_f] = f'[t_f] / w[t_f] with w[t_f] = 1. The mean
// posture of each window is handled by the DC policy (see settings.hpp). The scales
// are averaged. With WindowSelection::blend every pair's nearest window contributes,
// by a kernel on the power distances, the posture change direction-averaged as in
// core's blend (transfer/style_delta.hpp). With delta_smoothing_seconds > 0 the neighbours' blended differences
// (ΔR, Δμ) are smoothed over time with a Gaussian before Eq. 5 (and, for generalized,
// Eq. 8's phase targets too), so the change a frame gets cannot jump when its nearest
// window does. Windowed runs as one streamed pass (analysis, search in blocks, blend,
// smoothing, synthesis: see run()); no angle is taken, since Eq. 5 changes magnitudes
// only. Scratch lives in the caller-owned Workspace and grows only for a longer clip
// (the target's DOF signals still allocate per job, not per frame).

#include <vector>

#include "stylefill/spectral/smoothing.hpp"
#include "stylefill/transfer/phase_graph.hpp"
#include "stylefill/transfer/style_db.hpp"
#include "stylefill/transfer/window_search.hpp"

namespace stylefill::transfer {

// How much each clip of the database contributed, for provenance: a pair's share of
// all the weights counts for both of its clips, so the styled clips' shares sum to 1,
// and so do the neutral ones'. Per clip, not per pair (T² pairs per action, 2T clips).
struct TransferUsage {
  std::vector<double> clip_share;   // [clip of StyleDb::clips()]
  std::vector<int> segment_starts;  // Method::segmented: first frame of every segment (0 first)
  // clip_share += `share` for both clips of pair `p` of `db`.
  void add_pair(const StyleDb& db, int p, double share) {
    clip_share[db.pairs()[p].styled] += share;
    clip_share[db.pairs()[p].neutral] += share;
  }
};

// Per-thread scratch; make one per thread before the parallel region.
class Workspace {
 public:
  Workspace(const StyleDb& db, const spectral::FftPlans& plans, const TransferSettings& settings);
  spectral::FftScratch fft;
  std::vector<WindowScratch> windows;          // one per scale
  PhaseGraph graph;
  // Grown on demand, reused across jobs.
  std::vector<double> target_R, target_A, target_mu;  // generalized: [frame][dof][bin] / [frame][dof]
  // Windowed: one frame's blended ΔR, Δμ and DC ΔR, [per | dofs | dofs], and their
  // smoothing as a stream (a few σ of rows, not the clip); the windows of the frames
  // analysed but not yet synthesized, in a ring of a search block plus the smoother's
  // lag: centre shares [slot][dof][bin], AC peaks and μ [slot][dof].
  std::vector<double> row;
  spectral::StreamingBoxGaussian stream;
  std::vector<double> ring_C, ring_peak, ring_mu;
  std::vector<double> out;                            // [dof][frame]
  FeatureRows features;  // the target's windows, [frame][dof]
  WindowSearch search;
  std::vector<Neighbour> neighbours;
  std::vector<double> R, A, dR, Dprev, Dcur;          // one window's spectra, [dof][bin]
  std::vector<double> dmu, dR0;
  // WindowSelection::blend: one frame's pair distances, kernel weights, a sort scratch,
  // and the direction sum of the posture change [dof]; generalized: every frame's
  // normalised neighbour weights [frame][neighbour], which its phase targets share.
  std::vector<double> blend_d, blend_w, blend_sorted, blend_dir, frame_w;
  // Generalized with delta_smoothing_seconds > 0: every frame's blended ΔR, Δμ and DC ΔR, [frame][...];
  // for generalized one bin's mean phase targets as phasors [frame][edge][2], smoothed in
  // place over time, and Eq. 8's solved phase changes [frame][AC bin][dof].
  std::vector<double> frame_dR, frame_dmu, frame_dR0, frame_phase, phase_delta;
  spectral::BoxGaussian smoother;
  // Method::segmented: plans for segment lengths the caller's plans lack (this thread's).
  spectral::FftPlans segment_plans;
  Eigen::VectorXd e, delta;
};

// Generalized keeps the target's spectra and their changes for every frame (R, A, the
// smoothed ΔR and Eq. 8's phase changes, [frame][dof][bin]): a job that would need more
// than this is refused up front (windowed streams and needs a few σ of frames).
inline constexpr std::size_t kMaxGeneralizedTargetBytes = std::size_t{2} << 30;

struct WindowedTransferJob {
  const motion::Motion* target = nullptr;
  const StyleDb* db = nullptr;
  const TransferSettings* settings = nullptr;  // method windowed or generalized
  Workspace* workspace = nullptr;
  motion::Motion* output = nullptr;  // a copy of *target; its DOFs are overwritten
  TransferUsage* usage = nullptr;    // may be null
  // Checks the job before run(), as ozz's Validate(): every pointer set, settings of a
  // windowed method that the database was built for (StyleDb::check_settings: a core
  // database has no window index), a target of at least one frame that shares DOFs
  // with the database's layout, an output of the target's shape, and a workspace for
  // every scale. The error names the mismatch. A generalized job needs a database built
  // for generalized (the window phases, which windowed does not keep) and a target
  // whose per-frame spectra fit kMaxGeneralizedTargetBytes.
  Status validate() const;
  void run() const;  // validate() must have passed
};

}  // namespace stylefill::transfer
