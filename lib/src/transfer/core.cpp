#include "stylefill/transfer/core.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "stylefill/motion/euler.hpp"
#include "stylefill/spectral/power.hpp"
#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/transfer/style_delta.hpp"

namespace stylefill::transfer {

using motion::DofInfo;
using motion::DofKind;
using motion::Motion;

bool dof_signal(const Motion& m, const DofInfo& key, std::span<double> out) {
  assert(static_cast<int>(out.size()) == m.frame_count);
  for (int d = 0; d < m.dof_count(); ++d) {
    const DofInfo& info = m.dofs[d];
    if (info.kind == key.kind && info.joint == key.joint && info.channel == key.channel) {
      const auto s = m.dof(d);
      std::copy(s.begin(), s.end(), out.begin());
      return true;
    }
  }
  if (key.kind == DofKind::rotation || key.kind == DofKind::translation)
    for (std::size_t k = 0; k < m.fixed_channels.size(); ++k)
      if (m.fixed_channels[k] == key.channel) {
        std::fill(out.begin(), out.end(), m.fixed_value(k, 0));
        return true;
      }
  return false;
}

ClipSpectrum clip_spectrum(const Motion& m, const std::vector<DofInfo>& layout, const spectral::FftPlans& plans,
                           spectral::FftScratch& scratch, bool phases) {
  ClipSpectrum cs;
  cs.n = m.frame_count;
  cs.bins = spectral::bin_count(cs.n);
  cs.fs = 1.0 / m.frame_time;
  const int D = static_cast<int>(layout.size());
  cs.present.assign(D, 0);
  cs.R.assign(static_cast<std::size_t>(D) * cs.bins, 0.0);
  if (phases) cs.A.assign(cs.R.size(), 0.0);
  cs.mean.assign(D, 0.0);
  const spectral::FftPlanPair* plan = plans.find(cs.n);
  assert(plan && "FFT plan not prepared for this length");
  assert(m.values.size() == m.dofs.size() * static_cast<std::size_t>(m.frame_count) && "a clip's shape, without its DOFs");
  std::vector<double> sig(cs.n);
  for (int d = 0; d < D; ++d) {
    if (!dof_signal(m, layout[d], sig)) continue;
    cs.present[d] = 1;
    std::span<double> R(cs.R.data() + static_cast<std::size_t>(d) * cs.bins, cs.bins);
    if (phases) {
      std::span<double> A(cs.A.data() + static_cast<std::size_t>(d) * cs.bins, cs.bins);
      spectral::analyze(*plan, scratch, sig, R, A);
      cs.mean[d] = spectral::signed_dc(R[0], A[0]);
    } else {
      cs.mean[d] = spectral::signed_dc(R[0], spectral::analyze_amplitudes(*plan, scratch, sig, R));
    }
  }
  return cs;
}

Eigen::VectorXd clip_power(const ClipSpectrum& cs, const spectral::PowerSettings& settings) {
  const int D = static_cast<int>(cs.present.size());
  Eigen::VectorXd p(D);
  for (int d = 0; d < D; ++d) p[d] = spectral::drms_power(cs.amplitudes(d), cs.n, settings);
  return p;
}

void apply_eq5(std::span<double> R, std::span<double> A, std::span<const double> dR, double dmean,
               const TransferSettings& st) {
  const int bins = static_cast<int>(R.size());
  const int first = st.s_over_ac ? 1 : 0;
  double peak = 0;
  for (int k = first; k < bins; ++k) peak = std::max(peak, R[k]);
  const double inv_peak = peak > 0 ? 1.0 / peak : 0.0;
  for (int k = 1; k < bins; ++k) R[k] = std::max(0.0, R[k] + R[k] * inv_peak * dR[k]);
  apply_eq5_dc(R[0], A[0], inv_peak, dR[0], dmean, st);
}

void apply_eq5_dc(double& R0, double& A0, double inv_peak, double dR0, double dmean, const TransferSettings& st) {
  switch (st.dc) {
    case DcPolicy::signed_mean: {
      const double mean = spectral::signed_dc(R0, A0) + dmean;
      R0 = std::abs(mean);
      A0 = mean < 0 ? std::numbers::pi : 0.0;
      break;
    }
    case DcPolicy::magnitude: {
      // s[0] = R[0]/max R as printed; with the max over AC bins only, DC is not part
      // of the normalisation and gets the full difference (s[0] = 1).
      const double s0 = st.s_over_ac ? 1.0 : R0 * inv_peak;
      R0 = std::max(0.0, R0 + s0 * dR0);
      break;
    }
    case DcPolicy::keep: break;
  }
}

Status CoreTransferJob::validate() const {
  auto internal = [](const std::string& why) { return Status(make_error(ErrorCode::internal, "core transfer job: " + why)); };
  if (!target || !delta || !settings || !plans || !scratch || !output) return internal("a pointer is not set");
  const int n = target->frame_count;
  const std::size_t D = static_cast<std::size_t>(target->dof_count());
  if (n < 1) return make_error(ErrorCode::validation, "the target has no frames");
  if (!plans->find(n)) return internal("no FFT plan was prepared for " + std::to_string(n) + " frames");
  if (scratch->capacity() < n)
    return internal("the FFT scratch holds " + std::to_string(scratch->capacity()) + " frames, not " + std::to_string(n));
  if (output->frame_count != n || output->dof_count() != target->dof_count())
    return internal("the output is not shaped like the target");
  const int bins = spectral::bin_count(n);
  if (delta->bins != bins || delta->present.size() != D || delta->dmu.size() != D ||
      delta->dR.size() != D * static_cast<std::size_t>(bins) || (settings->ac != AcPolicy::eq5 && delta->ratio.size() != D))
    return internal("the style difference is not on the target's " + std::to_string(D) + " DOFs and " +
                    std::to_string(bins) + " bins");
  if (target_spectrum && !target_spectrum->fits(n, D))
    return internal("the given target spectrum is not the target's, or has no phases");
  return {};
}

void CoreTransferJob::run() const {
  assert(validate().ok());
  const Motion& t = *target;
  const int n = t.frame_count;
  const int bins = spectral::bin_count(n);
  const spectral::FftPlanPair* plan = plans->find(n);
  // The target spectrum of one DOF at a time (sized once per run).
  std::vector<double> R(bins), A(bins), R0(bins);
  for (int d = 0; d < t.dof_count(); ++d) {
    if (target_spectrum) {
      const auto r = target_spectrum->amplitudes(d), a = target_spectrum->phases(d);
      std::copy(r.begin(), r.end(), R.begin());
      std::copy(a.begin(), a.end(), A.begin());
    } else {
      spectral::analyze(*plan, *scratch, t.dof(d), R, A);
    }
    if (delta->present[d]) {
      if (settings->ac == AcPolicy::ratio) {
        // The posture through the DC policy, the motion around it as a scale.
        std::copy(R.begin(), R.end(), R0.begin());
        apply_eq5(R, A, delta->dR_of(d), delta->dmu[d], *settings);
        for (int k = 1; k < bins; ++k) R[k] = R0[k] * delta->ratio[d];
      } else {
        apply_eq5(R, A, delta->dR_of(d), delta->dmu[d], *settings);
        if (settings->ac == AcPolicy::eq5_then_ratio)
          for (int k = 1; k < bins; ++k) R[k] *= delta->ratio[d];
      }
    }
    spectral::synthesize(*plan, *scratch, R, A, output->dof(d));
  }
}

}  // namespace stylefill::transfer
