#include "stylefill/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stylefill/eval/features.hpp"
#include "stylefill/motion/dtw.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/spectral/spectrum.hpp"
#include "stylefill/transfer/core.hpp"
#include "stylefill/transfer/foot_plants.hpp"
#include "stylefill/transfer/settings.hpp"
#include "stylefill/base/dmath.hpp"

namespace stylefill::eval {

namespace {
constexpr int kGrid = 64;  // common frequency grid for NPSS, 0 .. fs/2

// Power spectrum (amplitude², AC only) of one signal on the common grid, normalised to sum 1.
std::vector<double> power_on_grid(std::span<const double> sig, spectral::FftPlans& plans) {
  const int n = static_cast<int>(sig.size());
  const auto& plan = plans.prepare(n);
  spectral::FftScratch scratch(n);
  std::vector<double> R(spectral::bin_count(n)), A(R.size());
  spectral::analyze(plan, scratch, sig, R, A);
  std::vector<double> p(R.size());
  for (std::size_t k = 0; k < R.size(); ++k) p[k] = k == 0 ? 0.0 : R[k] * R[k];
  std::vector<double> g(kGrid + 1, 0.0);
  spectral::resample_bins(p, n, g, 2 * kGrid);
  double s = 0;
  for (double v : g) s += v;
  if (s > 0)
    for (double& v : g) v /= s;
  return g;
}
}  // namespace

double npss(const motion::Motion& a, const motion::Motion& real) {
  spectral::FftPlans plans;
  std::vector<double> sa(a.frame_count), sr(real.frame_count);
  double total_w = 0, sum = 0;
  for (int d = 0; d < real.dof_count(); ++d) {
    if (!transfer::dof_signal(a, real.dofs[d], sa)) continue;
    const auto r = real.dof(d);
    std::copy(r.begin(), r.end(), sr.begin());
    const auto pa = power_on_grid(sa, plans), pr = power_on_grid(sr, plans);
    // Weight: the real DOF's AC power (its variance).
    double mean = 0, var = 0;
    for (double v : sr) mean += v / sr.size();
    for (double v : sr) var += (v - mean) * (v - mean) / sr.size();
    double emd = 0, ca = 0, cr = 0;
    for (int k = 0; k <= kGrid; ++k) {
      ca += pa[k];
      cr += pr[k];
      emd += std::abs(ca - cr);
    }
    sum += var * (1.0 - emd / kGrid);
    total_w += var;
  }
  return total_w > 0 ? sum / total_w : 1.0;
}

JointError dtw_joint_error(const motion::Animation& a, const motion::Animation& real) {
  const double H = motion::skeleton_height(real);
  const int J = real.skeleton->joint_count();
  const auto pa = root_relative_positions(a, 1.0).p, pr = root_relative_positions(real, 1.0).p;
  auto flat = [](const std::vector<Eigen::Vector3d>& p) {
    std::vector<double> out(p.size() * 3);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int k = 0; k < 3; ++k) out[3 * i + k] = p[i][k];
    return out;
  };
  const auto fa = flat(pa), fr = flat(pr);
  const motion::DtwResult r = motion::dtw(fa, a.frame_count, fr, real.frame_count, 3 * J);
  double sum = 0;
  for (auto [i, j] : r.path)
    for (int q = 0; q < J; ++q) sum += (pa[static_cast<std::size_t>(i) * J + q] - pr[static_cast<std::size_t>(j) * J + q]).norm();
  JointError e;
  e.mean = sum / (r.path.size() * J);
  e.percent_height = H > 0 ? 100.0 * e.mean / H : 0.0;
  return e;
}

double jerk(const motion::Animation& anim) {
  const int F = anim.frame_count, J = anim.skeleton->joint_count();
  if (F < 4) return 0.0;
  const auto p = motion::world_positions(anim);
  const double H = motion::skeleton_height(anim), dt3 = dmath::pow(anim.frame_time, 3);
  double sum = 0;
  for (int f = 3; f < F; ++f)
    for (int j = 0; j < J; ++j) {
      auto P = [&](int k) { return p[static_cast<std::size_t>(k) * J + j]; };
      sum += (P(f) - 3 * P(f - 1) + 3 * P(f - 2) - P(f - 3)).norm() / dt3;
    }
  return sum / ((F - 3) * J) / H;
}

double bone_length_deviation(const motion::Animation& anim, const motion::Animation& reference) {
  const motion::Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count();
  const auto p = motion::world_positions(anim), q = motion::world_positions(reference);
  const double H = motion::skeleton_height(reference);
  // A joint whose position channels move is carried by the root translation, not a bone.
  auto translated = [&](int j) {
    const auto chans = sk.channels(j);
    for (std::size_t k = 0; k < chans.size(); ++k) {
      if (bvh::is_rotation(chans[k])) continue;
      const auto s = reference.channel(sk.channel_begin(j) + static_cast<int>(k));
      if (*std::max_element(s.begin(), s.end()) - *std::min_element(s.begin(), s.end()) > 1e-9) return true;
    }
    return false;
  };
  double worst = 0;
  for (int j = 0; j < J; ++j) {
    const int par = sk.parent(j);
    if (par < 0 || translated(j)) continue;
    const double l0 = (q[j] - q[par]).norm();
    for (int f = 0; f < anim.frame_count; ++f) {
      const double l = (p[static_cast<std::size_t>(f) * J + j] - p[static_cast<std::size_t>(f) * J + par]).norm();
      worst = std::max(worst, std::abs(l - l0) / H);
    }
  }
  return worst;
}

int non_finite_count(const motion::Animation& anim) {
  int n = 0;
  for (double v : anim.values) n += std::isfinite(v) ? 0 : 1;
  return n;
}

double own_contact_skate(const motion::Animation& a) {
  const transfer::FootSettings feet = transfer::TransferSettings{}.feet;
  auto legs = transfer::find_legs(*a.skeleton, feet);
  if (!legs.ok()) return 0;
  return transfer::foot_skate(a, transfer::detect_contacts(a, *legs, feet), motion::skeleton_height(a));
}

double low_foot_speed(const motion::Animation& a) {
  const transfer::FootSettings feet = transfer::TransferSettings{}.feet;
  auto legs = transfer::find_legs(*a.skeleton, feet);
  const int F = a.frame_count, J = a.skeleton->joint_count(), up = feet.up_axis;
  if (!legs.ok() || legs->empty() || F < 2) return 0;
  const auto p = motion::world_positions(a);
  const double H = motion::skeleton_height(a);
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& leg : *legs)
    for (int f = 0; f < F; ++f) lowest = std::min(lowest, p[static_cast<std::size_t>(f) * J + leg.foot][up]);
  double sum = 0;
  int n = 0;
  for (const auto& leg : *legs)
    for (int f = 1; f < F; ++f) {
      const Eigen::Vector3d& now = p[static_cast<std::size_t>(f) * J + leg.foot];
      Eigen::Vector3d d = now - p[static_cast<std::size_t>(f - 1) * J + leg.foot];
      if (now[up] > lowest + kLowFoot * H) continue;
      d[up] = 0;
      sum += d.norm() / a.frame_time;
      ++n;
    }
  return n && H > 0 ? sum / n / H : 0.0;
}

double planted_foot_height(const motion::Animation& output, const motion::Animation& input) {
  const transfer::FootSettings feet = transfer::TransferSettings{}.feet;
  auto legs = transfer::find_legs(*input.skeleton, feet);
  if (!legs.ok() || legs->empty() || output.frame_count != input.frame_count) return 0;
  const transfer::Contacts c = transfer::detect_contacts(input, *legs, feet);
  const auto po = motion::world_positions(output), pi = motion::world_positions(input);
  const int J = input.skeleton->joint_count(), up = feet.up_axis;
  double sum = 0;
  int n = 0;
  for (std::size_t l = 0; l < c.legs.size(); ++l)
    for (int f = 0; f < input.frame_count; ++f)
      if (c.planted[l][f]) {
        const std::size_t k = static_cast<std::size_t>(f) * J + c.legs[l].foot;
        sum += po[k][up] - pi[k][up];
        ++n;
      }
  const double H = motion::skeleton_height(input);
  return n && H > 0 ? sum / n / H : 0.0;
}

}  // namespace stylefill::eval
