#include "stylefill/transfer/windowed.hpp"

#include <cassert>
#include <cmath>
#include <complex>
#include <numbers>

#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/transfer/core.hpp"
#include "stylefill/transfer/style_delta.hpp"
#include "stylefill/base/dmath.hpp"

namespace stylefill::transfer {

namespace {

bool same_key(const motion::DofInfo& a, const motion::DofInfo& b) {
  return a.kind == b.kind && a.joint == b.joint && a.channel == b.channel;
}

}  // namespace

Workspace::Workspace(const StyleDb& db, const spectral::FftPlans& plans, const TransferSettings& settings)
    : fft(plans.max_length()),
      graph(*db.clips().front().motion->skeleton, db.layout(), 1.0, settings.lambda_b_ratio) {
  for (const ScaleIndex& sc : db.scales()) windows.emplace_back(sc.N, static_cast<int>(db.layout().size()));
}

Status WindowedTransferJob::validate() const {
  if (!target || !db || !settings || !workspace || !output)
    return make_error(ErrorCode::internal, "windowed transfer job: a pointer is not set");
  if (!uses_windows(settings->method))
    return make_error(ErrorCode::validation,
                      "the windowed transfer job was given settings for method " + to_string(settings->method));
  SF_TRY(db->check_settings(*settings));
  if (settings->window_selection == WindowSelection::blend && settings->k_neighbours != 1)
    return make_error(ErrorCode::validation,
                      "k_neighbours is " + std::to_string(settings->k_neighbours) +
                          ", but window_selection blend takes every pair's nearest window; set window_selection "
                          "nearest to blend the k nearest");
  // Layouts may differ (a DOF one clip animates and another holds still): DOFs are
  // matched by key, and the target must share at least one with the database.
  int shared = 0;
  for (const motion::DofInfo& d : target->dofs)
    for (const motion::DofInfo& l : db->layout()) shared += same_key(d, l);
  if (shared == 0)
    return make_error(ErrorCode::validation, "the target's " + std::to_string(target->dof_count()) +
                                                 " DOFs share none with the style database for '" + db->style() +
                                                 "' (" + std::to_string(db->layout().size()) + " DOFs)");
  if (target->frame_count < 1) return make_error(ErrorCode::validation, "the target has no frames");
  if (output->dof_count() != target->dof_count() || output->frame_count != target->frame_count)
    return make_error(ErrorCode::internal, "windowed transfer job: the output is not shaped like the target");
  if (workspace->windows.size() < db->scales().size())
    return make_error(ErrorCode::internal, "windowed transfer job: the workspace was made for another database");
  if (settings->method == Method::generalized) {
    int bins = 0, N = 0;
    for (const ScaleIndex& sc : db->scales())
      if (sc.bins > bins) bins = sc.bins, N = sc.N;
    // target R and A, the smoothed ΔR and the phase changes: four doubles per frame, DOF and bin
    const std::size_t bytes =
        4 * sizeof(double) * static_cast<std::size_t>(target->frame_count) * db->layout().size() * static_cast<std::size_t>(bins);
    if (bytes > kMaxGeneralizedTargetBytes)
      return make_error(ErrorCode::validation,
                        "generalized transfer of a clip of " + std::to_string(target->frame_count) + " frames with windows of " +
                            std::to_string(N) + " frames would hold " + std::to_string(bytes >> 20) +
                            " MiB of per-frame spectra, more than " + std::to_string(kMaxGeneralizedTargetBytes >> 20) +
                            " MiB: use shorter window_seconds, or method windowed (which streams)");
  }
  return {};
}

namespace {

// One window scale of a job: its neighbours, their blended style differences, and the
// synthesis, windowed (one streamed pass) or generalized (Eq. 8, every frame held).
// The stages are the members below, in the order run() calls them.
struct ScalePass {
  const StyleDb& sdb;
  const TransferSettings& st;
  Workspace& ws;
  const DofSignals& sig;
  const ScaleIndex& sc;
  TransferUsage* usage;
  double frame_time;
  int D, T, N, bins, h;
  std::size_t per;
  bool generalized, blend;
  // Generalized: Eq. 8's edges, their count, the AC bins, and the phasors its phase term
  // reads (the style's change zdA, or the source's absolute zAs).
  const std::vector<std::pair<int, int>>& edges;
  std::size_t E, ac_bins;
  bool style_change;
  const std::vector<std::complex<float>>& z;
  int kk = 0;  // neighbours per frame
  double sigma = 0;
  bool smooth = false;

  ScalePass(const StyleDb& db, const TransferSettings& settings, Workspace& workspace, const DofSignals& signals,
            const ScaleIndex& scale, TransferUsage* u, double frame_time_seconds, int frames)
      : sdb(db), st(settings), ws(workspace), sig(signals), sc(scale), usage(u), frame_time(frame_time_seconds),
        D(static_cast<int>(db.layout().size())), T(frames), N(scale.N), bins(scale.bins), h(scale.N / 2),
        per(static_cast<std::size_t>(D) * scale.bins), generalized(settings.method == Method::generalized),
        blend(settings.window_selection == WindowSelection::blend), edges(workspace.graph.edges()), E(edges.size()),
        ac_bins(static_cast<std::size_t>(scale.bins - 1)), style_change(settings.phase_term == PhaseTerm::style_change),
        z(style_change ? scale.zdA : scale.zAs) {}

  void run(WindowScratch& win) {
    find_neighbours(win);
    size_scratch();
    // Smoothing over time: every frame's blend first, then a Gaussian along t (three box
    // filters, renormalised at the clip's ends: spectral/smoothing.hpp). When all three
    // boxes are one frame wide (σ below about 0.58 frames, or a σ that underflows for a
    // clip with an absurd frame time) smoothing is the identity, and the per-frame path runs.
    sigma = st.delta_smoothing_seconds / frame_time;
    smooth = T > 1 && spectral::box_widths_for_gaussian(std::min(sigma, static_cast<double>(T))) != std::array<int, 3>{1, 1, 1};
    if (generalized)
      run_generalized();
    else
      run_windowed(win);
  }

  // Generalized: every target window's power feature and spectra, then the neighbours
  // of all. Windowed finds them block by block in run_windowed; here they are only sized.
  void find_neighbours(WindowScratch& win) {
    ws.features.resize(T, D);
    std::vector<double>& pw = ws.dmu;  // reused as a D-vector here
    pw.resize(D);
    win.bind(sig);
    if (!generalized) {
      const int columns = blend ? ws.search.pair_columns(sc) : WindowSearch::nearest_columns(sc, st.k_neighbours);
      ws.neighbours.resize(static_cast<std::size_t>(T) * columns);
      return;
    }
    ws.target_R.resize(T * per);
    ws.target_A.resize(T * per);
    ws.target_mu.resize(static_cast<std::size_t>(T) * D);
    for (int t = 0; t < T; ++t) {
      analyze_window(win, t, {.phases = true});
      window_power(win, st.power, pw);
      for (int d = 0; d < D; ++d) ws.features(t, d) = pw[d];
      std::copy(win.R.begin(), win.R.end(), ws.target_R.begin() + static_cast<std::ptrdiff_t>(t * per));
      std::copy(win.A.begin(), win.A.end(), ws.target_A.begin() + static_cast<std::ptrdiff_t>(t * per));
      std::copy(win.mean.begin(), win.mean.end(), ws.target_mu.begin() + static_cast<std::ptrdiff_t>(t) * D);
    }
    if (blend)
      ws.search.nearest_per_pair(sc, ws.features, ws.neighbours);
    else
      ws.search.nearest(sc, ws.features, std::max(1, st.k_neighbours), ws.neighbours);
  }

  void size_scratch() {
    kk = static_cast<int>(ws.neighbours.size()) / T;
    ws.blend_d.resize(kk);
    ws.blend_w.resize(kk);
    ws.blend_sorted.resize(kk);
    ws.blend_dir.resize(D);
    ws.R.resize(per);
    ws.A.resize(per);
    ws.dR.resize(per);
    ws.Dprev.resize(per);
    ws.Dcur.resize(per);
    ws.dmu.resize(D);
    ws.dR0.resize(D);
  }

  // The neighbours' weights at frame t into ws.blend_w (blend: the kernel on the pairs'
  // distances; nearest: inverse distance, k = 1: weight 1); returns their sum.
  double weights_at(int t) {
    const Neighbour* nbs = ws.neighbours.data() + static_cast<std::size_t>(t) * kk;
    if (blend) {
      for (int i = 0; i < kk; ++i) ws.blend_d[i] = std::sqrt(nbs[i].distance2);
      blend_weights(ws.blend_d, st.window_blend_width, ws.blend_w, ws.blend_sorted);
    } else {
      for (int i = 0; i < kk; ++i) ws.blend_w[i] = 1.0 / (std::sqrt(nbs[i].distance2) + 1e-9);
    }
    double wsum = 0;
    for (int i = 0; i < kk; ++i) wsum += ws.blend_w[i];
    return wsum;
  }

  // The neighbours' differences at frame t into dR [dof][bin], dmu and dR0 [dof]:
  // nearest, blended by inverse distance (k = 1: weight 1); blend, by the kernel on the
  // pairs' distances, and the posture change is each pair's whole-clip Δμ (a window's
  // own Δμ is mostly the pose mismatch of its matched frames: 50-200° on Bandai),
  // direction and length averaged apart as blend_deltas does; DcPolicy::magnitude's
  // |μ^s| − |μ^r| is the whole clips' too. ΔR is divided by the total weight, not per
  // DOF: a pair whose clip lacks a DOF votes −R^r on it (one skeleton per database
  // makes that rare; blend_deltas keeps per-DOF sums). `record` adds the shares to usage.
  void blend_at(int t, double* dR_out, double* dmu_out, double* dR0_out, bool record) {
    std::fill(dR_out, dR_out + per, 0.0);
    std::fill(dmu_out, dmu_out + D, 0.0);
    std::fill(dR0_out, dR0_out + D, 0.0);
    const Neighbour* nbs = ws.neighbours.data() + static_cast<std::size_t>(t) * kk;
    const double wsum = weights_at(t);
    blend_dR(nbs, wsum, dR_out);
    double length = 0, length_w = 0;
    if (blend) std::fill(ws.blend_dir.begin(), ws.blend_dir.end(), 0.0);
    for (int i = 0; i < kk; ++i) {
      const Neighbour& nb = nbs[i];
      const double wgt = ws.blend_w[i] / wsum;
      if (!blend) {
        const float* dmu = sc.dmu.data() + static_cast<std::size_t>(nb.window) * D;
        for (int d = 0; d < D; ++d) {
          dmu_out[d] += wgt * dmu[d];
          dR0_out[d] += wgt * sc.dR0[static_cast<std::size_t>(nb.window) * D + d];
        }
      } else {
        const StylePair& pair = sdb.pairs()[sc.owner[nb.window].first];
        for (int d = 0; d < D; ++d) dR0_out[d] += wgt * pair.dR0[d];
        const std::vector<double>& dmu = pair.dmu;
        if (pair.dmu_norm > 0) {
          const double norm = pair.dmu_norm;
          length += wgt * norm;
          length_w += wgt;
          for (int d = 0; d < D; ++d) ws.blend_dir[d] += wgt * dmu[d] / norm;
        }
      }
      if (record && usage) usage->add_pair(sdb, sc.owner[nb.window].first, wgt * sc.weight / T);
    }
    if (blend) {
      double dir2 = 0;
      for (int d = 0; d < D; ++d) dir2 += ws.blend_dir[d] * ws.blend_dir[d];
      if (dir2 > 0 && length_w > 0) {
        const double scale = (length / length_w) / std::sqrt(dir2);
        for (int d = 0; d < D; ++d) dmu_out[d] = ws.blend_dir[d] * scale;
      }
    }
  }

  // ΔR = Σ_i w_i·ΔR_i, added in pair order; four pairs per sweep of dR_out (the same
  // additions in the same order, so the same bits, with a quarter of the traffic).
  void blend_dR(const Neighbour* nbs, double wsum, double* dR_out) const {
    for (int i0 = 0; i0 < kk; i0 += 4) {
      const int m = std::min(4, kk - i0);
      const float* src[4];
      double wg[4];
      for (int j = 0; j < 4; ++j) {
        const int i = i0 + std::min(j, m - 1);
        src[j] = sc.dR.data() + static_cast<std::size_t>(nbs[i].window) * per;
        wg[j] = j < m ? ws.blend_w[i] / wsum : 0.0;
      }
      if (m == 4) {
        for (std::size_t x = 0; x < per; ++x)
          dR_out[x] = (((dR_out[x] + wg[0] * src[0][x]) + wg[1] * src[1][x]) + wg[2] * src[2][x]) + wg[3] * src[3][x];
      } else {
        for (int j = 0; j < m; ++j)
          for (std::size_t x = 0; x < per; ++x) dR_out[x] += wg[j] * src[j][x];
      }
    }
  }

  // Windowed, one pass over the windows as a stream: frame t is analysed, its feature
  // joins the search block, and once a block's neighbours are known its frames' ΔR, Δμ
  // and DC ΔR (one row [per | D | D]) go through the smoother (the bits of smoothing the
  // three arrays whole; the identity when not smoothing). A frame comes out lag() rows
  // later and is synthesized from its window kept in a ring (synthesize_windowed). Memory
  // holds a block and a few σ of rows, not the clip.
  void run_windowed(WindowScratch& win) {
    std::vector<double>& pw = ws.dmu;  // reused as a D-vector here
    const std::size_t width = per + 2 * static_cast<std::size_t>(D);
    ws.row.resize(width);
    ws.stream.begin(T, width, smooth ? sigma : 0.0);
    const int slots = WindowSearch::kQueryBlock + ws.stream.lag() + 1;
    ws.ring_C.resize(static_cast<std::size_t>(slots) * per);
    ws.ring_peak.resize(static_cast<std::size_t>(slots) * D);
    ws.ring_mu.resize(static_cast<std::size_t>(slots) * D);
    int next = 0;  // the next frame to come out of the smoother
    auto drain = [&] {
      for (auto r = ws.stream.pop(); !r.empty(); r = ws.stream.pop()) synthesize_windowed(next++, slots, r.data());
    };
    for (int b0 = 0; b0 < T; b0 += WindowSearch::kQueryBlock) {
      const int n = std::min(WindowSearch::kQueryBlock, T - b0);
      for (int t = b0; t < b0 + n; ++t) {
        analyze_window(win, t, {.centre = true});
        window_power(win, st.power, pw);
        for (int d = 0; d < D; ++d) ws.features(t, d) = pw[d];
        const std::size_t slot = static_cast<std::size_t>(t % slots);
        std::copy(win.centre.begin(), win.centre.end(), ws.ring_C.begin() + static_cast<std::ptrdiff_t>(slot * per));
        std::copy(win.mean.begin(), win.mean.end(), ws.ring_mu.begin() + static_cast<std::ptrdiff_t>(slot * D));
        for (int d = 0; d < D; ++d) ws.ring_peak[slot * D + d] = win.peak_ac(d);
      }
      if (blend)
        ws.search.nearest_per_pair_rows(sc, ws.features, b0, n, ws.neighbours);
      else
        ws.search.nearest_rows(sc, ws.features, st.k_neighbours, b0, n, ws.neighbours);
      for (int t = b0; t < b0 + n; ++t) {
        blend_at(t, ws.row.data(), ws.row.data() + per, ws.row.data() + per + D, true);
        ws.stream.push(ws.row);
        drain();
      }
    }
    ws.stream.finish();
    drain();
    assert(next == T);
  }

  // Eq. 5 changes magnitudes only, R'[k] = max(0, 1 + ΔR[k]/max R)·R[k], so frame t's
  // centre sample is μ' plus each AC bin's share scaled by that gain.
  void synthesize_windowed(int t, int slots, const double* row) {
    const std::size_t slot = static_cast<std::size_t>(t % slots);
    const double *dR = row, *dmu = row + per, *dR0 = row + per + D;
    for (int d = 0; d < D; ++d) {
      if (!sig.present[d]) continue;  // not written back
      const double mu = ws.ring_mu[slot * D + d], peak_ac = ws.ring_peak[slot * D + d];
      double R0 = std::abs(mu), A0 = mu < 0 ? std::numbers::pi : 0.0;
      const double peak = st.s_over_ac ? peak_ac : std::max(peak_ac, R0);
      const double inv_peak = peak > 0 ? 1.0 / peak : 0.0;
      apply_eq5_dc(R0, A0, inv_peak, dR0[d], dmu[d], st);
      const double* C = ws.ring_C.data() + slot * per + static_cast<std::size_t>(d) * bins;
      const double* dRd = dR + static_cast<std::size_t>(d) * bins;
      double v = spectral::signed_dc(R0, A0);
      for (int b = 1; b < bins; ++b) v += std::max(0.0, 1.0 + inv_peak * dRd[b]) * C[b];
      ws.out[static_cast<std::size_t>(d) * T + t] += v * sc.weight;
    }
  }

  // Generalized with smoothing: every frame's blend, then smoothed along t; usage is
  // recorded here once.
  void smooth_blends() {
    ws.frame_dR.resize(static_cast<std::size_t>(T) * per);
    ws.frame_dmu.resize(static_cast<std::size_t>(T) * D);
    ws.frame_dR0.resize(static_cast<std::size_t>(T) * D);
    for (int t = 0; t < T; ++t)
      blend_at(t, ws.frame_dR.data() + t * per, ws.frame_dmu.data() + static_cast<std::size_t>(t) * D,
               ws.frame_dR0.data() + static_cast<std::size_t>(t) * D, true);
    ws.smoother.run(ws.frame_dR, T, per, sigma);
    ws.smoother.run(ws.frame_dmu, T, static_cast<std::size_t>(D), sigma);
    ws.smoother.run(ws.frame_dR0, T, static_cast<std::size_t>(D), sigma);
  }

  // Eq. 5 for frame t: fills ws.R/ws.A with R̂ (DC slot: |μ̂|, sign in A) and returns
  // the modification in ws.Dcur (AC: R̂ − R; DC slot: μ̂ − μ, signed).
  void eq5_frame(int t, bool record) {
    const double* tR = ws.target_R.data() + t * per;
    const double* tA = ws.target_A.data() + t * per;
    const double* tmu = ws.target_mu.data() + static_cast<std::size_t>(t) * D;
    if (smooth) {
      std::copy_n(ws.frame_dR.data() + t * per, per, ws.dR.begin());
      std::copy_n(ws.frame_dmu.data() + static_cast<std::size_t>(t) * D, D, ws.dmu.begin());
      std::copy_n(ws.frame_dR0.data() + static_cast<std::size_t>(t) * D, D, ws.dR0.begin());
    } else {
      blend_at(t, ws.dR.data(), ws.dmu.data(), ws.dR0.data(), record);
    }
    for (int d = 0; d < D; ++d) {
      std::span<double> R(ws.R.data() + static_cast<std::size_t>(d) * bins, bins);
      std::span<double> A(ws.A.data() + static_cast<std::size_t>(d) * bins, bins);
      std::copy(tR + d * bins, tR + (d + 1) * bins, R.begin());
      std::copy(tA + d * bins, tA + (d + 1) * bins, A.begin());
      // The window's DC carries its posture μ (the windowed signal itself is mean-free).
      R[0] = std::abs(tmu[d]);
      A[0] = tmu[d] < 0 ? std::numbers::pi : 0.0;
      std::span<double> dR(ws.dR.data() + static_cast<std::size_t>(d) * bins, bins);
      dR[0] = ws.dR0[d];
      if (sig.present[d]) apply_eq5(R, A, dR, ws.dmu[d], st);
      double* Dm = ws.Dcur.data() + static_cast<std::size_t>(d) * bins;
      Dm[0] = spectral::signed_dc(R[0], A[0]) - tmu[d];
      for (int b = 1; b < bins; ++b) Dm[b] = R[b] - tR[d * bins + b];
    }
  }

  // Generalized (Eq. 8). Magnitudes: the smoothness term acts on the modification,
  // D(t) = (D̂(t) + λs·D(t−1)) / (1 + λs), so an unchanged target stays unchanged.
  // Phases: Eq. 8's relaxed and binary terms, solved exactly per bin (solve_phases).
  void run_generalized() {
    if (smooth) smooth_blends();
    start_modification();
    ws.frame_w.resize(static_cast<std::size_t>(T) * kk);
    for (int t = 0; t < T; ++t) {
      const double wsum = weights_at(t);
      for (int i = 0; i < kk; ++i) ws.frame_w[static_cast<std::size_t>(t) * kk + i] = ws.blend_w[i] / wsum;
    }
    ws.e.resize(static_cast<Eigen::Index>(E));
    const bool smoothed_phases = smooth && ac_bins > 0 && E > 0;
    if (smoothed_phases) solve_smoothed_phases();
    for (int t = 0; t < T; ++t) synthesize_generalized(t, smoothed_phases);
  }

  // The first frame's D(t−1) comes from a backward pass over one window (§4).
  void start_modification() {
    const double ls = st.lambda_s;
    const int init = std::min(T, N);
    eq5_frame(init - 1, false);
    ws.Dprev = ws.Dcur;
    for (int t = init - 2; t >= 0; --t) {
      eq5_frame(t, false);
      for (std::size_t x = 0; x < per; ++x) ws.Dprev[x] = (ws.Dcur[x] + ls * ws.Dprev[x]) / (1 + ls);
    }
  }

  // Each edge target e (the relative phase of two DOFs) is taken from every neighbour
  // the magnitudes blend, with the same weights, as the weighted mean of their unit
  // phasors: Σ_n w_n·z_i·conj(z_j) over frame t's neighbours n (PhaseTerm::paper: times
  // the target's e^{−i(A_i − A_j)}), into cs[0] (real) and cs[1] (imaginary).
  void edge_phasor(int t, int b, std::size_t q, double* cs) const {
    const Neighbour* nbs = ws.neighbours.data() + static_cast<std::size_t>(t) * kk;
    const double* w = ws.frame_w.data() + static_cast<std::size_t>(t) * kk;
    const std::size_t i = static_cast<std::size_t>(edges[q].first) * bins + b;
    const std::size_t j = static_cast<std::size_t>(edges[q].second) * bins + b;
    double re = 0, im = 0;
    for (int n = 0; n < kk; ++n) {
      const std::complex<float>* zw = z.data() + static_cast<std::size_t>(nbs[n].window) * per;
      const double ir = zw[i].real(), ii = zw[i].imag(), jr = zw[j].real(), ji = zw[j].imag();
      re += w[n] * (ir * jr + ii * ji);
      im += w[n] * (ii * jr - ir * ji);
    }
    if (!style_change) {
      const double* tA = ws.target_A.data() + t * per;
      const double a = tA[i] - tA[j], c = dmath::cos(a), sn = dmath::sin(a);
      const double r2 = re * c + im * sn;
      im = im * c - re * sn;
      re = r2;
    }
    cs[0] = re;
    cs[1] = im;
  }

  // The target of a mean phasor: its angle times its length (at most 1), so where the
  // neighbours disagree it shrinks toward no change instead of taking an arbitrary angle.
  static double edge_target(const double* cs) {
    const double length = std::min(1.0, dmath::hypot(cs[0], cs[1]));
    return length > 0 ? length * dmath::atan2(cs[1], cs[0]) : 0.0;
  }

  // Smoothed, one bin at a time: the mean phasors are smoothed over time like the
  // magnitudes, then each frame's solution is kept [frame][AC bin][dof].
  void solve_smoothed_phases() {
    ws.frame_phase.resize(static_cast<std::size_t>(T) * E * 2);
    ws.phase_delta.resize(static_cast<std::size_t>(T) * ac_bins * D);
    for (int b = 1; b < bins; ++b) {
      for (int t = 0; t < T; ++t)
        for (std::size_t q = 0; q < E; ++q)
          edge_phasor(t, b, q, ws.frame_phase.data() + (static_cast<std::size_t>(t) * E + q) * 2);
      ws.smoother.run(ws.frame_phase, T, E * 2, sigma);
      for (int t = 0; t < T; ++t) {
        for (std::size_t q = 0; q < E; ++q)
          ws.e[static_cast<Eigen::Index>(q)] = edge_target(ws.frame_phase.data() + (static_cast<std::size_t>(t) * E + q) * 2);
        ws.graph.solve(ws.e, ws.delta);
        double* out = ws.phase_delta.data() + (static_cast<std::size_t>(t) * ac_bins + (b - 1)) * D;
        for (int d = 0; d < D; ++d) out[d] = ws.delta[d];
      }
    }
  }

  // Frame t: the smoothed modification gives R'' and the DC, the target its phases plus
  // Eq. 8's phase changes; the window's centre sample goes into the output.
  void synthesize_generalized(int t, bool smoothed_phases) {
    const double ls = st.lambda_s;
    eq5_frame(t, true);
    const double* tR = ws.target_R.data() + t * per;
    const double* tA = ws.target_A.data() + t * per;
    const double* tmu = ws.target_mu.data() + static_cast<std::size_t>(t) * D;
    for (std::size_t x = 0; x < per; ++x) ws.Dprev[x] = (ws.Dcur[x] + ls * ws.Dprev[x]) / (1 + ls);
    for (int d = 0; d < D; ++d) {
      double* R = ws.R.data() + static_cast<std::size_t>(d) * bins;
      double* A = ws.A.data() + static_cast<std::size_t>(d) * bins;
      const double* Dm = ws.Dprev.data() + static_cast<std::size_t>(d) * bins;
      const double mu = tmu[d] + Dm[0];
      R[0] = std::abs(mu);
      A[0] = mu < 0 ? std::numbers::pi : 0.0;
      for (int b = 1; b < bins; ++b) {
        R[b] = std::max(0.0, tR[d * bins + b] + Dm[b]);
        A[b] = tA[d * bins + b];
      }
    }
    for (int b = 1; b < bins; ++b) {
      if (smoothed_phases) {
        const double* delta = ws.phase_delta.data() + (static_cast<std::size_t>(t) * ac_bins + (b - 1)) * D;
        for (int d = 0; d < D; ++d) ws.A[static_cast<std::size_t>(d) * bins + b] += delta[d];
        continue;
      }
      for (std::size_t q = 0; q < E; ++q) {
        double cs[2];
        edge_phasor(t, b, q, cs);
        ws.e[static_cast<Eigen::Index>(q)] = edge_target(cs);
      }
      ws.graph.solve(ws.e, ws.delta);
      for (int d = 0; d < D; ++d) ws.A[static_cast<std::size_t>(d) * bins + b] += ws.delta[d];
    }
    for (int d = 0; d < D; ++d) {
      std::span<const double> R(ws.R.data() + static_cast<std::size_t>(d) * bins, bins);
      std::span<const double> A(ws.A.data() + static_cast<std::size_t>(d) * bins, bins);
      ws.out[static_cast<std::size_t>(d) * T + t] += spectral::synthesize_sample(R, A, N, h) * sc.weight;
    }
  }
};

}  // namespace

void WindowedTransferJob::run() const {
  assert(validate().ok());
  const auto& layout = db->layout();
  const int D = static_cast<int>(layout.size());
  const int T = target->frame_count;
  const DofSignals sig = dof_signals(*target, layout);
  Workspace& ws = *workspace;
  ws.out.assign(static_cast<std::size_t>(D) * T, 0.0);
  if (usage) usage->clip_share.assign(db->clips().size(), 0.0);
  for (std::size_t s = 0; s < db->scales().size(); ++s)
    ScalePass(*db, *settings, ws, sig, db->scales()[s], usage, target->frame_time, T).run(ws.windows[s]);

  // Write back onto the target's DOFs (DOFs outside the layout stay as they were).
  assert(output->frame_count == T);
  for (int od = 0; od < output->dof_count(); ++od)
    for (int d = 0; d < D; ++d)
      if (same_key(output->dofs[od], layout[d]) && sig.present[d]) {
        std::copy_n(ws.out.begin() + static_cast<std::ptrdiff_t>(d) * T, T, output->dof(od).begin());
        break;
      }
}

}  // namespace stylefill::transfer
