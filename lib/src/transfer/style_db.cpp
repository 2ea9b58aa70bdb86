#include "stylefill/transfer/style_db.hpp"

#include <omp.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include "stylefill/motion/dtw.hpp"
#include "stylefill/motion/euler.hpp"
#include "stylefill/spectral/power.hpp"
#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/transfer/spectrum_cache.hpp"
#include "stylefill/transfer/style_delta.hpp"
#include "stylefill/transfer/window_search.hpp"
#include "stylefill/base/dmath.hpp"

namespace stylefill::transfer {

namespace {

// Same joint names, parents and channel layout: DOF keys then mean the same thing
// (offsets may differ: other performers, other bone lengths).
bool same_skeleton(const motion::Skeleton& a, const motion::Skeleton& b) {
  if (&a == &b) return true;
  if (a.joint_count() != b.joint_count() || a.channel_count() != b.channel_count()) return false;
  for (int j = 0; j < a.joint_count(); ++j) {
    if (a.joint(j).name != b.joint(j).name || a.parent(j) != b.parent(j)) return false;
    const auto ca = a.channels(j), cb = b.channels(j);
    if (!std::equal(ca.begin(), ca.end(), cb.begin(), cb.end())) return false;
  }
  return true;
}

// Frame-major DOF values for DTW: the DOFs both clips have.
std::vector<double> frame_major(const DofSignals& s, const std::vector<int>& dofs) {
  std::vector<double> out(static_cast<std::size_t>(s.frames) * dofs.size());
  for (int f = 0; f < s.frames; ++f)
    for (std::size_t k = 0; k < dofs.size(); ++k) out[f * dofs.size() + k] = s.dof(dofs[k])[f];
  return out;
}

}  // namespace

std::vector<std::array<int, 2>> StyleDb::pair_indices() const {
  std::vector<std::array<int, 2>> out;
  out.reserve(pairs_.size());
  for (const StylePair& p : pairs_) out.push_back({p.styled, p.neutral});
  return out;
}

Result<std::shared_ptr<const StyleDb>> StyleDb::build(std::vector<LibraryClip> clips, const std::string& neutral,
                                                      const std::string& style, const TransferSettings& settings,
                                                      spectral::FftPlans& plans, SpectrumCache* cache) {
  auto db = std::make_shared<StyleDb>();
  db->style_ = style;
  db->neutral_ = neutral;
  db->power_ = settings.power;
  db->built_ = settings;
  SF_TRY(db->keep_clips(std::move(clips)));
  if (uses_windows(settings.method) && db->kept_spectra_)
    return make_error(ErrorCode::internal, "a windowed style database needs its clips' DOFs, and some were let go");
  SF_TRY(db->check_clips(plans));
  db->make_spectra(plans, cache);
  // Per-frame signals and DTW paths only for what reads them: the window caches, and
  // their DTW pairing. The core method reads whole-clip spectra only.
  const bool windowed = uses_windows(settings.method);
  std::vector<DofSignals> signals;
  if (windowed)
    for (const auto& c : db->clips_) signals.push_back(dof_signals(*c.motion, db->layout_));
  db->make_pairs(windowed);
  if (!windowed && settings.selection == SourceSelection::blend) db->group_pair_postures();
  if (!windowed) return std::shared_ptr<const StyleDb>(std::move(db));
  if (settings.pairing == Pairing::dtw) db->align_pairs(signals);
  SF_TRY(db->make_window_index(signals));
  return std::shared_ptr<const StyleDb>(std::move(db));
}

namespace {

// The clips of actions that have both styles, in an order that depends on the clips
// alone (not their ids, which depend on the import order).
std::vector<const LibraryClip*> usable_in_order(std::span<const LibraryClip* const> clips, const std::string& neutral,
                                                const std::string& style) {
  std::map<std::string, std::pair<bool, bool>> has;
  for (const LibraryClip* c : clips) {
    if (c->style == neutral) has[c->action].first = true;
    if (c->style == style) has[c->action].second = true;
  }
  std::vector<const LibraryClip*> out;
  for (const LibraryClip* c : clips) {
    const auto it = has.find(c->action);
    if (it == has.end() || !it->second.first || !it->second.second) continue;
    if (c->style == neutral || c->style == style) out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const LibraryClip* a, const LibraryClip* b) {
    return std::tie(a->action, a->style, a->take, a->name) < std::tie(b->action, b->style, b->take, b->name);
  });
  return out;
}

}  // namespace

std::vector<motion::DofInfo> StyleDb::layout_of(std::span<const LibraryClip* const> clips, const std::string& neutral,
                                                const std::string& style) {
  for (const LibraryClip* c : usable_in_order(clips, neutral, style))
    if (c->style == neutral) return c->motion->dofs;
  return {};
}

Status StyleDb::keep_clips(std::vector<LibraryClip> clips) {
  std::vector<const LibraryClip*> all;
  for (const LibraryClip& c : clips) all.push_back(&c);
  for (const LibraryClip* c : usable_in_order(all, neutral_, style_)) {
    clips_.push_back(std::move(clips[static_cast<std::size_t>(c - clips.data())]));
    const LibraryClip& kept = clips_.back();
    if (!kept.spectra) continue;
    // kept_extra_: the DOFs every kept clip holds beyond its layout.
    const std::vector<motion::DofInfo>& extra = kept.spectra->on->extra;
    if (!kept_spectra_) kept_extra_ = extra;
    std::erase_if(kept_extra_, [&](const motion::DofInfo& d) { return std::find(extra.begin(), extra.end(), d) == extra.end(); });
    kept_spectra_ = true;
  }
  if (clips_.empty())
    return make_error(ErrorCode::not_found, "style '" + style_ + "' exists in no action that also has '" + neutral_ +
                                                "' clips, so there is nothing to learn it from");
  return {};
}

Status StyleDb::check_clips(spectral::FftPlans& plans) {
  const motion::Skeleton& sk = *clips_.front().motion->skeleton;
  for (const auto& c : clips_)
    if (!same_skeleton(sk, *c.motion->skeleton))
      return make_error(ErrorCode::validation, "clip '" + c.name + "' has a different skeleton from '" +
                                                   clips_.front().name + "'; a style database needs one skeleton");
  reference_ = clips_.front().motion->reference;
  auto same_reference = [&](const motion::RotationReferencePtr& r) {
    if (r == reference_) return true;
    if (!r || !reference_ || r->joint.size() != reference_->joint.size()) return false;
    for (std::size_t j = 0; j < r->joint.size(); ++j)
      if (r->joint[j].coeffs() != reference_->joint[j].coeffs()) return false;
    return true;
  };
  for (const auto& c : clips_)
    if (!same_reference(c.motion->reference))
      return make_error(ErrorCode::internal, "clip '" + c.name + "' was decomposed with another rotation reference");
  // The layout: the first neutral clip's DOFs (layout_of's rule, as keep_clips orders them).
  for (const auto& c : clips_)
    if (c.style == neutral_) {
      layout_ = c.motion->dofs;
      break;
    }
  for (const LibraryClip& c : clips_)
    if (c.spectra && c.spectra->on->layout != layout_)
      return make_error(ErrorCode::internal, "clip '" + c.name + "' kept its spectra on another layout than its "
                                             "style database's, and its DOFs were let go");
  const double fps = 1.0 / clips_.front().motion->frame_time;
  for (const auto& c : clips_) {
    if (std::abs(1.0 / c.motion->frame_time - fps) > 1e-6 * fps)
      return make_error(ErrorCode::validation, "clip '" + c.name + "' has another frame rate; a style database needs one");
    plans.prepare(c.motion->frame_count);
  }
  return {};
}

void StyleDb::make_spectra(const spectral::FftPlans& plans, SpectrumCache* cache) {
  // Whole-clip spectra (the neutral clips' from the cache when it has them, a clip's kept
  // ones when its DOFs were let go) and power, clip by clip in parallel.
  const int C = static_cast<int>(clips_.size());
  spectra_.resize(C);
  clip_power_.resize(C);
#pragma omp parallel
  {
    std::optional<spectral::FftScratch> scratch;
#pragma omp for schedule(dynamic)
    for (int i = 0; i < C; ++i) {
      const LibraryClip& c = clips_[i];
      const bool shared = cache && c.style == neutral_;
      std::shared_ptr<const ClipSpectrum> s = c.spectra ? std::shared_ptr<const ClipSpectrum>(c.spectra, &c.spectra->on_layout)
                                              : shared  ? cache->find(c.motion, layout_)
                                                        : nullptr;
      if (!s) {
        if (!scratch) scratch.emplace(plans.max_length());
        // No phases: the blend reads amplitudes and means (a target's phases are
        // prepare_target's, on its own DOFs).
        s = std::make_shared<const ClipSpectrum>(clip_spectrum(*c.motion, layout_, plans, *scratch, false));
        if (shared) cache->put(c.motion, layout_, s);
      }
      clip_power_[i] = transfer::clip_power(*s, built_.power);
      spectra_[i] = std::move(s);
    }
  }
}

void StyleDb::make_pairs(bool windowed) {
  const int D = static_cast<int>(layout_.size());
  for (int n = 0; n < static_cast<int>(clips_.size()); ++n) {
    if (clips_[n].style != neutral_) continue;
    for (int s = 0; s < static_cast<int>(clips_.size()); ++s) {
      if (clips_[s].style != style_ || clips_[s].action != clips_[n].action) continue;
      StylePair p;
      p.neutral = n;
      p.styled = s;
      p.action = clips_[n].action;
      // The whole clips' posture change, for the windowed blend (core sums its own into
      // pair_groups): 2 x D values per pair, 15 MB at 39 takes per cell.
      if (!windowed) {
        pairs_.push_back(std::move(p));
        continue;
      }
      const ClipSpectrum& src = *spectra_[s];
      const ClipSpectrum& ref = *spectra_[n];
      p.dmu.assign(D, 0.0);
      p.dR0.assign(D, 0.0);
      for (int d = 0; d < D; ++d)
        if (src.present[d] && ref.present[d]) {
          p.dmu[d] = layout_[d].kind == motion::DofKind::rotation ? motion::unwrap_near(src.mean[d] - ref.mean[d], 0.0)
                                                                      : src.mean[d] - ref.mean[d];
          p.dR0[d] = std::abs(src.mean[d]) - std::abs(ref.mean[d]);
        }
      double norm2 = 0;
      for (int d = 0; d < D; ++d) norm2 += p.dmu[d] * p.dmu[d];
      p.dmu_norm = std::sqrt(norm2);
      pairs_.push_back(std::move(p));
    }
  }
  {
    std::set<std::string> a;
    for (const StylePair& p : pairs_) a.insert(p.action);
    actions_.assign(a.begin(), a.end());
  }
}

void StyleDb::group_pair_postures() {
  std::vector<std::vector<double>> power(clips_.size());
  for (std::size_t c = 0; c < power.size(); ++c) power[c] = dof_powers(*spectra_[c]);
  std::vector<const ClipSpectrum*> spectra;
  for (const auto& sp : spectra_) spectra.push_back(sp.get());
  // Each pair's posture is summed into its group and dropped: T² pairs per action.
  const bool ratios = built_.ac != AcPolicy::eq5;
  pair_groups_ = group_pairs(
      spectra, pair_indices(),
      [&](std::size_t k, StyleDelta& scratch) -> const StyleDelta& {
        const StylePair& p = pairs_[k];
        pair_posture(*spectra_[p.styled], power[p.styled], *spectra_[p.neutral], power[p.neutral], layout_,
                     built_.ratio_prior, ratios, scratch);
        return scratch;
      },
      ratios);
  grouped_ = true;
}

Status StyleDb::check_dofs(const std::vector<motion::DofInfo>& dofs) const {
  if (serves(dofs)) return {};
  return make_error(ErrorCode::internal, "stylize: the style database for '" + style_ +
                                             "' keeps no spectra on some of this target's DOFs, and has let go of the "
                                             "clips' DOFs it would need");
}

bool StyleDb::serves(const std::vector<motion::DofInfo>& dofs) const {
  if (!kept_spectra_) return true;
  // A view reads the DOFs the layout lacks from each clip: from its kept spectra, if any.
  auto has = [](const std::vector<motion::DofInfo>& in, const motion::DofInfo& d) {
    return std::find(in.begin(), in.end(), d) != in.end();
  };
  return std::all_of(dofs.begin(), dofs.end(), [&](const motion::DofInfo& d) { return has(layout_, d) || has(kept_extra_, d); });
}

void StyleDb::align_pairs(const std::vector<DofSignals>& signals) {
  const int D = static_cast<int>(layout_.size());
  const int dtw_pairs = static_cast<int>(pairs_.size());
#pragma omp parallel for schedule(dynamic)
  for (int k = 0; k < dtw_pairs; ++k) {
    StylePair& p = pairs_[k];
    std::vector<int> common;
    for (int d = 0; d < D; ++d)
      if (signals[p.neutral].present[d] && signals[p.styled].present[d]) common.push_back(d);
    const auto a = frame_major(signals[p.neutral], common), b = frame_major(signals[p.styled], common);
    p.match = motion::dtw(a, signals[p.neutral].frames, b, signals[p.styled].frames, static_cast<int>(common.size())).match;
  }
}

Status StyleDb::make_window_index(const std::vector<DofSignals>& signals) {
  const int D = static_cast<int>(layout_.size());
  const double fps = 1.0 / clips_.front().motion->frame_time;
  // Window caches per distinct window length: at 30 fps the paper's 17, 19 and 21
  // frames at 120 fps all round to 5 frames, which is then one scale of weight 1.
  // Only the windowed methods read them.
  std::vector<std::pair<int, int>> lengths;  // (N, how many configured scales give it)
  for (double sec : built_.window_seconds) {
    if (!(sec * fps <= kMaxWindowFrames))
      return make_error(ErrorCode::validation, "a window of " + std::to_string(sec) + " s at " + std::to_string(fps) +
                                                   " frames per second is longer than " +
                                                   std::to_string(kMaxWindowFrames) + " frames");
    const int N = window_frames(sec, fps);
    auto it = std::find_if(lengths.begin(), lengths.end(), [N](const auto& l) { return l.first == N; });
    if (it == lengths.end())
      lengths.push_back({N, 1});
    else
      ++it->second;
  }
  // What the caches below will hold, checked before anything is allocated.
  std::size_t windows = 0, bytes = 0;
  int longest = 0;
  for (const StylePair& p : pairs_) windows += static_cast<std::size_t>(signals[p.neutral].frames);
  for (const auto& [N, count] : lengths) {
    longest = std::max(longest, N);
    const std::size_t spectra = built_.method == Method::generalized ? 5 : 1;  // dR (and the phasors zdA, zAs)
    const std::size_t per_window = static_cast<std::size_t>(D) * (spectra * sizeof(float) * spectral::bin_count(N) +
                                                                  2 * sizeof(float) + sizeof(double)) +
                                   sizeof(double) + sizeof(std::pair<int, int>);
    bytes += windows * per_window;
  }
  if (bytes > kMaxWindowCacheBytes)
    return make_error(ErrorCode::validation,
                      "the window caches would need " + std::to_string(bytes >> 20) + " MiB (" +
                          std::to_string(windows) + " neutral windows, " + std::to_string(D) + " DOFs, windows of up to " +
                          std::to_string(longest) + " frames), more than " +
                          std::to_string(kMaxWindowCacheBytes >> 20) + " MiB: use shorter window_seconds");
  // Each thread's window scratch (sliding sums, spectra and tables) grows with the
  // window and the DOFs, not with the clips: bounded on its own.
  if (const std::size_t scratch = WindowScratch::bytes(longest, D); scratch > kMaxWindowScratchBytes)
    return make_error(ErrorCode::validation,
                      "a thread's window scratch would need " + std::to_string(scratch >> 20) + " MiB (" +
                          std::to_string(D) + " DOFs, windows of " + std::to_string(longest) + " frames), more than " +
                          std::to_string(kMaxWindowScratchBytes >> 20) + " MiB: use shorter window_seconds");
  for (const auto& [N, count] : lengths) scales_.push_back(build_scale(N, count, signals));
  return {};
}

ScaleIndex StyleDb::build_scale(int N, int count, const std::vector<DofSignals>& signals) const {
  const int D = static_cast<int>(layout_.size());
  ScaleIndex sc;
  sc.N = N;
  sc.weight = static_cast<double>(count) / built_.window_seconds.size();
  sc.bins = spectral::bin_count(sc.N);
  std::vector<int> offset(pairs_.size() + 1, 0);
  for (std::size_t k = 0; k < pairs_.size(); ++k)
    offset[k + 1] = offset[k] + signals[pairs_[k].neutral].frames;
  const int W = offset.back();
  sc.features.resize(W, D);
  sc.owner.resize(W);
  const std::size_t per = static_cast<std::size_t>(D) * sc.bins;
  // Phases only for generalized (Eq. 8's phase terms); windowed changes magnitudes.
  const bool phases = built_.method == Method::generalized;
  sc.dR.resize(W * per);
  sc.zdA.resize(phases ? W * per : 0);
  sc.zAs.resize(phases ? W * per : 0);
  sc.dmu.resize(static_cast<std::size_t>(W) * D);
  sc.dR0.resize(static_cast<std::size_t>(W) * D);
#pragma omp parallel
  {
    WindowScratch ref(sc.N, D), src(sc.N, D);
    std::vector<double> pw(D);
    Eigen::MatrixXd styled_features;
    // Pairing::nearest: every styled window's R, A and μ, kept from the in-order pass
    // (a matched window is then read, not analysed out of order: a restart each).
    std::vector<double> styled_R, styled_A, styled_mu;
#pragma omp for schedule(dynamic)
    for (int k = 0; k < static_cast<int>(pairs_.size()); ++k) {
      const StylePair& p = pairs_[k];
      const DofSignals& ns = signals[p.neutral];
      const DofSignals& ss = signals[p.styled];
      ref.bind(ns);
      src.bind(ss);
      if (built_.pairing == Pairing::nearest) {
        styled_features.resize(ss.frames, D);
        styled_R.resize(static_cast<std::size_t>(ss.frames) * per);
        styled_A.resize(phases ? static_cast<std::size_t>(ss.frames) * per : 0);
        styled_mu.resize(static_cast<std::size_t>(ss.frames) * D);
        for (int j = 0; j < ss.frames; ++j) {
          analyze_window(src, j, {.phases = phases});
          window_power(src, built_.power, pw);
          for (int d = 0; d < D; ++d) styled_features(j, d) = pw[d];
          std::copy(src.R.begin(), src.R.end(), styled_R.begin() + static_cast<std::ptrdiff_t>(j * per));
          if (phases) std::copy(src.A.begin(), src.A.end(), styled_A.begin() + static_cast<std::ptrdiff_t>(j * per));
          std::copy(src.mean.begin(), src.mean.end(), styled_mu.begin() + static_cast<std::ptrdiff_t>(j) * D);
        }
      }
      for (int i = 0; i < ns.frames; ++i) {
        const int w = offset[k] + i;
        analyze_window(ref, i, {.phases = phases});
        window_power(ref, built_.power, pw);
        for (int d = 0; d < D; ++d) sc.features(w, d) = pw[d];
        int j = built_.pairing == Pairing::dtw ? p.match[i] : 0;  // nearest: found below
        if (built_.pairing == Pairing::nearest) {
          double best = std::numeric_limits<double>::infinity();
          for (int jj = 0; jj < ss.frames; ++jj) {
            const double dist = (styled_features.row(jj).transpose() - sc.features.row(w).transpose()).squaredNorm();
            if (dist < best) {
              best = dist;
              j = jj;
            }
          }
        }
        // The styled window's R, A and μ: kept (nearest) or analysed now (dtw: its
        // matches ascend, so this slides).
        const double *Rs_all = src.R.data(), *As_all = src.A.data(), *mu_s = src.mean.data();
        if (built_.pairing == Pairing::nearest) {
          Rs_all = styled_R.data() + static_cast<std::size_t>(j) * per;
          As_all = phases ? styled_A.data() + static_cast<std::size_t>(j) * per : nullptr;
          mu_s = styled_mu.data() + static_cast<std::size_t>(j) * D;
        } else {
          analyze_window(src, j, {.phases = phases});
        }
        sc.owner[w] = {k, i};
        for (int d = 0; d < D; ++d) {
          // A posture difference of a rotation is an angle: the shorter way round.
          const double dmu = layout_[d].kind == motion::DofKind::rotation
                                 ? motion::unwrap_near(mu_s[d] - ref.mean[d], 0.0)
                                 : mu_s[d] - ref.mean[d];
          sc.dmu[static_cast<std::size_t>(w) * D + d] = static_cast<float>(dmu);
          sc.dR0[static_cast<std::size_t>(w) * D + d] = static_cast<float>(std::abs(mu_s[d]) - std::abs(ref.mean[d]));
          const auto Rr = ref.amplitudes(d), Ar = ref.phases(d);
          const double* Rs = Rs_all + static_cast<std::size_t>(d) * sc.bins;
          const double* As = phases ? As_all + static_cast<std::size_t>(d) * sc.bins : nullptr;
          const std::size_t at = w * per + static_cast<std::size_t>(d) * sc.bins;
          for (int b = 0; b < sc.bins; ++b) sc.dR[at + b] = static_cast<float>(Rs[b] - Rr[b]);
          if (phases)
            for (int b = 0; b < sc.bins; ++b) {
              sc.zdA[at + b] = std::complex<float>(dmath::polar(1.0, As[b] - Ar[b]));
              sc.zAs[at + b] = std::complex<float>(dmath::polar(1.0, As[b]));
            }
        }
      }
    }
  }
  return sc;
}

Eigen::VectorXd StyleDb::clip_power(const motion::Motion& m, const spectral::FftPlans& plans,
                                    spectral::FftScratch& scratch) const {
  return transfer::clip_power(clip_spectrum(m, layout_, plans, scratch), power_);
}

std::vector<std::pair<int, double>> StyleDb::rank_pairs(const Eigen::VectorXd& power) const {
  std::vector<std::pair<int, double>> out;
  for (int k = 0; k < static_cast<int>(pairs_.size()); ++k)
    out.push_back({k, (clip_power_[pairs_[k].neutral] - power).squaredNorm()});
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  return out;
}

Status StyleDb::check_settings(const TransferSettings& job) const {
  auto mismatch = [&](const std::string& what, const std::string& built, const std::string& asked) {
    return Status(make_error(ErrorCode::validation,
                             "the style database for '" + style_ + "' was built with " + what + " " + built +
                                 ", but the transfer asks for " + asked + "; build it with the transfer's settings"));
  };
  auto seconds = [](const std::vector<double>& w) {
    std::string out;
    for (double x : w) {
      if (!out.empty()) out += '/';
      out += std::to_string(x);
    }
    return out.empty() ? std::string("none") : out;
  };
  if (uses_windows(job.method)) {
    if (scales_.empty())
      return mismatch("method", to_string(built_.method) + " (no window index)", to_string(job.method));
    if (job.window_seconds != built_.window_seconds)
      return mismatch("windows of", seconds(built_.window_seconds) + " s", seconds(job.window_seconds) + " s");
    if (job.pairing != built_.pairing) return mismatch("pairing", to_string(built_.pairing), to_string(job.pairing));
    if (job.method == Method::generalized && built_.method != Method::generalized)
      return mismatch("method", to_string(built_.method) + " (no window phases)", to_string(job.method));
  }
  if (kept_spectra_ && job.selection != SourceSelection::blend)
    return make_error(ErrorCode::validation, "the style database for '" + style_ +
                                                 "' keeps some clips' spectra instead of their DOFs, which serves the "
                                                 "core blend only; build it from decomposed clips for this transfer");
  if (job.power.include_dc != built_.power.include_dc)
    return mismatch("power include_dc", built_.power.include_dc ? "true" : "false", job.power.include_dc ? "true" : "false");
  return {};
}

std::vector<std::pair<std::string, double>> StyleDb::action_distances(const Eigen::VectorXd& power) const {
  std::map<std::string, double> best;
  for (const auto& [k, d] : rank_pairs(power)) {
    auto it = best.find(pairs_[k].action);
    if (it == best.end() || d < it->second) best[pairs_[k].action] = d;
  }
  std::vector<std::pair<std::string, double>> out(best.begin(), best.end());
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  return out;
}

void StyleDb::nearest(int scale, const FeatureRows& queries, int k, std::vector<Neighbour>& out) const {
  WindowSearch search;
  search.nearest(scales_[scale], queries, k, out);
}

void StyleDb::nearest_per_pair(int scale, const FeatureRows& queries, std::vector<Neighbour>& out) const {
  WindowSearch search;
  search.nearest_per_pair(scales_[scale], queries, out);
}

}  // namespace stylefill::transfer
