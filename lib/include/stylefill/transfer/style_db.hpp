#pragma once
// The style database of paper §3.1 and §4 for one target style S. It holds every
// action that has both S and the neutral style, pairs each neutral clip with a styled
// clip of the same action, and caches, for every window of every neutral clip and
// every scale, its skeletal power (Eq. 6) and the style difference it stands for:
// ΔR = R^s − R^r, Δμ = μ^s − μ^r and the phases needed by Eq. 8. Styled windows are
// matched to neutral ones by DTW of the two clips (Pairing::dtw) or by skeletal power
// (Pairing::nearest). Built once per style, then read-only and shared by all threads.

#include <Eigen/Core>
#include <complex>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "stylefill/motion/motion.hpp"
#include "stylefill/spectral/fft.hpp"
#include "stylefill/transfer/core.hpp"
#include "stylefill/transfer/grouped_blend.hpp"
#include "stylefill/transfer/settings.hpp"
#include "stylefill/transfer/style_delta.hpp"
#include "stylefill/transfer/windows.hpp"

namespace stylefill::transfer {

// The DOFs keep_spectra keeps a clip's spectra on: a database's layout
// (StyleDb::layout_of), and the DOFs its targets have that the layout lacks.
struct SpectraLayouts {
  std::vector<motion::DofInfo> layout, extra;
};

// What a core blend reads of a clip whose DOFs were let go (keep_spectra): its
// whole-clip spectra without phases on `on->layout`, and on `on->extra` (for the
// database's views; may be empty).
struct KeptSpectra {
  std::shared_ptr<const SpectraLayouts> on;  // shared by the clips of one keep_spectra
  ClipSpectrum on_layout, extra;
};

// A clip the database may draw on, with the labels provenance needs.
struct LibraryClip {
  std::int64_t id = 0;
  std::string name, action, style, hash;
  std::shared_ptr<const motion::Motion> motion;
  std::string skeleton;  // skeleton identity (a hash); a StyleDb uses one skeleton
  std::string take;
  // Set when `motion` is the clip's shape only (skeleton, length, frame time, DOFs and
  // reference; no values): what keep_spectra kept of it instead.
  std::shared_ptr<const KeptSpectra> spectra = nullptr;
};

// Replaces each clip's DOFs by their spectra on `on` (LibraryClip::spectra, the motion
// kept as its shape), in parallel on `threads` (0: omp_get_max_threads()): a fill's styled clips, so that a style's
// DOFs are never all held at once. Prepares `plans` for their lengths, so nothing else
// may use `plans` meanwhile. A database built from such clips serves the core blend only
// (StyleDb::check_settings).
void keep_spectra(std::span<LibraryClip* const> clips, const SpectraLayouts& on, spectral::FftPlans& plans, int threads);

// A neutral clip and a styled clip of the same action.
struct StylePair {
  int neutral = -1;        // index into StyleDb::clips()
  int styled = -1;
  std::string action;
  std::vector<int> match;  // neutral frame -> styled frame (DTW); built only for windowed methods with Pairing::dtw
  // [dof of the layout]: the whole clips' posture change μ^s − μ^r (rotations the shorter
  // way round, as pair_delta), 0 where either clip lacks the DOF; what a window of this
  // pair contributes to the posture under WindowSelection::blend. Windowed databases
  // only: empty, with dR0, for core (whose blend reads pair_groups).
  std::vector<double> dmu;
  double dmu_norm = 0;      // |dmu|, for the direction average
  std::vector<double> dR0;  // [dof]: |μ^s| − |μ^r| of the whole clips (DcPolicy::magnitude under blend)
};

// Skeletal power features, one row per window (row-major: a window's values are
// contiguous for the distance loop).
using FeatureRows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Per scale: one row per neutral window.
struct ScaleIndex {
  int N = 0;
  int bins = 0;
  double weight = 1;  // share of this length among the configured scales (they may round alike)
  FeatureRows features;                    // windows × dofs, skeletal power
  std::vector<std::pair<int, int>> owner;  // (pair, neutral frame)
  std::vector<float> dR;                   // [window][dof][bin]: R^s − R^r
  // [window][dof][bin]: the phases as unit phasors, e^{i(A^s − A^r)} and e^{iA^s}, so that
  // Eq. 8's edge targets of several windows average on the circle (empty unless built
  // for generalized).
  std::vector<std::complex<float>> zdA, zAs;
  std::vector<float> dmu;                  // [window][dof]: μ^s − μ^r
  std::vector<float> dR0;                  // [window][dof]: |μ^s| − |μ^r| (DcPolicy::magnitude)
};

// A neighbour of a query window.
struct Neighbour {
  int window = -1;
  double distance2 = 0;
};

// What StyleDb::build may allocate for the windowed methods: windows of at most
// kMaxWindowFrames frames, and window caches (one spectrum per neutral window, five for generalized) of at
// most kMaxWindowCacheBytes, with window scratch of at most kMaxWindowScratchBytes per
// thread. Settings or clips beyond that are refused up front.
inline constexpr int kMaxWindowFrames = 1 << 20;
inline constexpr std::size_t kMaxWindowCacheBytes = std::size_t{4} << 30;
// And one thread's WindowScratch for the longest window (WindowScratch::bytes).
inline constexpr std::size_t kMaxWindowScratchBytes = std::size_t{256} << 20;

class SpectrumCache;

// The core blend's inputs on a DOF layout other than the database's: for a target whose
// animated DOFs are not the layout's (a channel that stays still in the layout's clip
// moves in the target). The numbers are clip_spectrum's and pair_delta's on `dofs`:
// rows the layout has are the database's, the others computed or a kept clip's
// (KeptSpectra). Amplitudes and means
// only (A is empty): the blend reads no phases of the database's clips.
struct LayoutView {
  LayoutView() = default;
  LayoutView(const LayoutView&) = delete;  // its spectra point into its own `extra`
  LayoutView& operator=(const LayoutView&) = delete;
  std::vector<motion::DofInfo> dofs;
  double ratio_prior = 0;
  // Per clip of the database, on `dofs`: present and means copied, amplitudes referenced
  // (ClipSpectrum::rows) in the database's spectra, or for the DOFs its layout lacks in
  // `extra` or the clip's KeptSpectra. Valid while the database lives (it holds its views).
  std::vector<ClipSpectrum> spectra;
  // Per clip: clip_spectrum on the DOFs the layout lacks (none if it lacks none; empty
  // for a clip with KeptSpectra).
  std::vector<ClipSpectrum> extra;
  // The pairs grouped by neutral clip with their postures (pair_delta with with_dR
  // false, on `dofs`) summed, and their ratios when the database's ac_policy reads them
  // (else `ratio_prior` changes nothing, and one view serves every prior); the postures
  // themselves are not kept.
  PairGroups groups;
};

class StyleDb {
 public:
  // Builds the database for `style`. `clips` may hold any styles and actions; those
  // not usable are ignored. Prepares FFT plans for the clip lengths (not thread safe:
  // call outside parallel regions; each window scratch makes its own plan under FFTW's
  // planner lock, spectral/sliding.hpp); window caches only for the windowed
  // methods (core reads none). Fails if no action has both S and neutral. `spectra`, if
  // given, serves the neutral clips' whole-clip spectra computed by an earlier build and
  // keeps the new ones (the same numbers either way). Clips whose DOFs were let go
  // (keep_spectra) bring their spectra, on the layout the database gets; a windowed
  // database needs every clip's DOFs.
  static Result<std::shared_ptr<const StyleDb>> build(std::vector<LibraryClip> clips, const std::string& neutral,
                                                      const std::string& style, const TransferSettings& settings,
                                                      spectral::FftPlans& plans, SpectrumCache* spectra = nullptr);
  // The layout build() gives a database of `clips`: the DOFs of its first neutral clip,
  // which must be decomposed; empty when no action has both styles.
  static std::vector<motion::DofInfo> layout_of(std::span<const LibraryClip* const> clips, const std::string& neutral,
                                                const std::string& style);

  const std::string& style() const { return style_; }
  const std::string& neutral() const { return neutral_; }  // the corpus's neutral style
  const std::vector<motion::DofInfo>& layout() const { return layout_; }
  // The rotation reference every clip was decomposed with; decompose targets with it.
  const motion::RotationReferencePtr& reference() const { return reference_; }
  // The clips; one with `spectra` set has a motion without values (keep_spectra).
  const std::vector<LibraryClip>& clips() const { return clips_; }
  const std::vector<StylePair>& pairs() const { return pairs_; }
  // Every pair as (styled, neutral) clip indices, in pairs() order (blend_pairs' form).
  std::vector<std::array<int, 2>> pair_indices() const;
  const std::vector<ScaleIndex>& scales() const { return scales_; }  // empty for core
  // The actions of its pairs, sorted.
  const std::vector<std::string>& actions() const { return actions_; }
  // The settings the database was built with (what provenance records as used).
  const TransferSettings& built_with() const { return built_; }
  // Whether a transfer with `job` may read this database: a windowed method needs a
  // window index built with its windows and pairing, and the power measure must agree.
  // The error names the setting, what the database holds and what the job asks for.
  Status check_settings(const TransferSettings& job) const;

  // Whole-clip skeletal power of `m` on the layout (Eq. 6, one value per DOF).
  Eigen::VectorXd clip_power(const motion::Motion& m, const spectral::FftPlans& plans,
                             spectral::FftScratch& scratch) const;
  // Pairs ranked by the distance of their neutral clip's whole-clip power to `power`
  // (nearest first, ties by index): Table 1's choice of the action to transfer from.
  std::vector<std::pair<int, double>> rank_pairs(const Eigen::VectorXd& power) const;
  // Per action: the smallest power distance of its neutral clips to `power`.
  std::vector<std::pair<std::string, double>> action_distances(const Eigen::VectorXd& power) const;

  // The k nearest neutral windows (squared power distance) of each query row, exact,
  // nearest first with ties broken by window index, so results never depend on threads.
  // (WindowSearch with its own scratch; the windowed job keeps one per thread.)
  void nearest(int scale, const FeatureRows& queries, int k, std::vector<Neighbour>& out) const;
  // Each pair's nearest neutral window to each query row (WindowSelection::blend): out is
  // [query][pair with windows at this scale], every row sorted nearest first with ties by
  // window index, so its first entry is nearest(scale, queries, 1)'s.
  void nearest_per_pair(int scale, const FeatureRows& queries, std::vector<Neighbour>& out) const;

  // Whole-clip spectra of a clip on the layout (for the core method), without phases (A
  // empty), unless the SpectrumCache gave a target's.
  const ClipSpectrum& clip_spectrum_of(int clip) const { return *spectra_[clip]; }
  // Whole-clip skeletal power of clip `clip` per DOF of layout() (Eq. 6).
  const Eigen::VectorXd& clip_power_of(int clip) const { return clip_power_[clip]; }
  // The pairs grouped by neutral clip with their postures (and amplitude ratios, when
  // the database's ac_policy reads them) summed (pair_delta with with_dR false, on the
  // layout), made at build time for the core blend, which reads them for every target.
  // Null for a windowed database, for another selection, or for a job that reads ratios
  // (`reads_ratios`) they lack or were made with another `ratio_prior`.
  const PairGroups* pair_groups(double ratio_prior, bool reads_ratios) const {
    if (!grouped_) return nullptr;
    if (reads_ratios && (!pair_groups_.ratios || ratio_prior != built_.ratio_prior)) return nullptr;
    return &pair_groups_;
  }
  // The database on a target's DOFs `dofs` (which are not the layout's), made on the
  // first call for those DOFs and `ratio_prior` and kept with the database: the targets
  // of one clip share it, instead of each recomputing every clip's spectra. Thread safe
  // (the first caller makes it, the others wait). `plans` must hold the clips' lengths.
  // Null for DOFs it does not serve().
  std::shared_ptr<const LayoutView> on_layout(const std::vector<motion::DofInfo>& dofs, double ratio_prior,
                                              const spectral::FftPlans& plans) const;
  // Whether a target on `dofs` can be stylized: always, unless some clips' DOFs were let
  // go (keep_spectra); then when their kept spectra hold every DOF of `dofs` that the
  // layout lacks.
  bool serves(const std::vector<motion::DofInfo>& dofs) const;
  // serves(dofs), as the error that refuses such a target.
  Status check_dofs(const std::vector<motion::DofInfo>& dofs) const;
  // How many views on_layout has made so far.
  std::size_t layout_views() const {
    std::lock_guard<std::mutex> lock(views_mutex_);
    return views_.size();
  }

 private:
  // build()'s stages, in order. keep_clips: the clips of actions with both styles, in
  // canonical order; check_clips: one skeleton, reference and frame rate, the layout, the
  // FFT plans; then whole-clip spectra and powers, the pairs (with their whole-clip
  // posture for the windowed methods), and what the method reads of them.
  Status keep_clips(std::vector<LibraryClip> clips);
  Status check_clips(spectral::FftPlans& plans);
  void make_spectra(const spectral::FftPlans& plans, SpectrumCache* cache);
  void make_pairs(bool windowed);
  // Core blend: every pair's posture and ratio summed into its neutral clip's group.
  void group_pair_postures();
  // Pairing::dtw: each pair's frame match by DTW of its clips' DOF signals.
  void align_pairs(const std::vector<DofSignals>& signals);
  // The window caches, one scale per distinct window length, refused up front when
  // they or a thread's scratch would pass kMaxWindowCacheBytes / kMaxWindowScratchBytes.
  Status make_window_index(const std::vector<DofSignals>& signals);
  ScaleIndex build_scale(int N, int count, const std::vector<DofSignals>& signals) const;

  std::string style_, neutral_;
  std::vector<motion::DofInfo> layout_;
  motion::RotationReferencePtr reference_;
  std::vector<LibraryClip> clips_;
  std::vector<std::shared_ptr<const ClipSpectrum>> spectra_;
  std::vector<Eigen::VectorXd> clip_power_;
  std::vector<StylePair> pairs_;
  std::vector<std::string> actions_;
  PairGroups pair_groups_;  // when the core blend reads them (grouped_)
  bool grouped_ = false;
  std::vector<ScaleIndex> scales_;
  bool kept_spectra_ = false;  // some clips bring their spectra instead of their DOFs
  std::vector<motion::DofInfo> kept_extra_;  // the DOFs beyond the layout that all their KeptSpectra hold
  spectral::PowerSettings power_;
  TransferSettings built_;
  mutable std::mutex views_mutex_;  // guards views_
  mutable std::vector<std::shared_ptr<const LayoutView>> views_;
};

}  // namespace stylefill::transfer
