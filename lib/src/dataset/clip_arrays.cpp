#include "stylefill/dataset/clip_arrays.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "stylefill/motion/fk.hpp"

namespace stylefill::dataset {

int root_joint_of(const motion::Skeleton& skeleton) {
  std::vector<int> children(skeleton.joint_count(), 0);
  for (int j = 1; j < skeleton.joint_count(); ++j) ++children[skeleton.parent(j)];
  for (int j = 0; j < skeleton.joint_count(); ++j)
    if (children[j] >= 2) return j;
  return 0;
}

namespace {

// Local rotations as unit quaternions, w first; the sign of each joint's first frame
// makes w >= 0 and each later frame keeps the hemisphere of the one before.
void fill_rotations(const motion::Animation& anim, std::vector<double>& out) {
  const int J = anim.skeleton->joint_count(), F = anim.frame_count;
  out.assign(static_cast<std::size_t>(F) * J * 4, 0.0);
  for (int j = 0; j < J; ++j) {
    Eigen::Quaterniond prev = Eigen::Quaterniond::Identity();
    for (int f = 0; f < F; ++f) {
      Eigen::Quaterniond q(motion::local_rotation(anim, j, f));
      q.normalize();
      const double dot = f == 0 ? q.w() : prev.coeffs().dot(q.coeffs());
      if (dot < 0) q.coeffs() = -q.coeffs();
      prev = q;
      double* o = &out[(static_cast<std::size_t>(f) * J + j) * 4];
      o[0] = q.w();
      o[1] = q.x();
      o[2] = q.y();
      o[3] = q.z();
    }
  }
}

}  // namespace

Result<ClipArrays> clip_arrays(const motion::Animation& anim, int root_joint, const std::vector<transfer::Leg>& legs,
                               const transfer::FootSettings& feet, const std::string& where) {
  for (std::size_t i = 0; i < anim.values.size(); ++i)
    if (!std::isfinite(anim.values[i]))
      return make_error(ErrorCode::validation, "channel " + std::to_string(i / anim.frame_count) + " frame " +
                                                   std::to_string(i % anim.frame_count) +
                                                   " is not finite; the npz export holds finite numbers only",
                        where);
  const motion::Skeleton& sk = *anim.skeleton;
  const int J = sk.joint_count(), F = anim.frame_count, L = static_cast<int>(legs.size());
  ClipArrays a;
  fill_rotations(anim, a.rotations);
  a.translations.resize(static_cast<std::size_t>(F) * J * 3);
  for (int f = 0; f < F; ++f)
    for (int j = 0; j < J; ++j) {
      const Eigen::Vector3d t = motion::local_translation(anim, j, f);
      for (int k = 0; k < 3; ++k) a.translations[(static_cast<std::size_t>(f) * J + j) * 3 + k] = t[k];
    }
  std::vector<int> read = {root_joint};
  for (const transfer::Leg& l : legs) read.push_back(l.foot);
  const std::vector<Eigen::Vector3d> world = motion::world_positions(anim, read);
  a.root.resize(static_cast<std::size_t>(F) * 3);
  for (int f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) a.root[static_cast<std::size_t>(f) * 3 + k] = world[static_cast<std::size_t>(f) * J + root_joint][k];
  const transfer::Contacts contacts = transfer::detect_contacts(anim, legs, feet, world);
  a.contacts.resize(static_cast<std::size_t>(F) * L);
  for (int l = 0; l < L; ++l)
    for (int f = 0; f < F; ++f) a.contacts[static_cast<std::size_t>(f) * L + l] = contacts.planted[l][f] ? 1 : 0;
  for (const double v : a.rotations)
    if (!std::isfinite(v)) return make_error(ErrorCode::validation, "a joint rotation is not finite", where);
  for (const double v : a.root)
    if (!std::isfinite(v)) return make_error(ErrorCode::validation, "the root position is not finite", where);
  return a;
}

void Moments::add(const Moments& o) {
  if (o.n == 0) return;
  if (n == 0) {
    *this = o;
    return;
  }
  const double total = n + o.n;
  for (std::size_t k = 0; k < mean.size(); ++k) {
    const double delta = o.mean[k] - mean[k];
    mean[k] += delta * (o.n / total);
    m2[k] += o.m2[k] + delta * delta * (n * o.n / total);
  }
  n = total;
}

std::vector<double> Moments::stddev() const {
  std::vector<double> s(m2.size(), 0.0);
  if (n > 0)
    for (std::size_t k = 0; k < s.size(); ++k) s[k] = std::sqrt(m2[k] / n);
  return s;
}

namespace {

// Two-pass moments of `rows` rows of `dims` values each, laid out row-major.
Moments moments_of(const double* rows, std::size_t count, std::size_t dims, std::size_t stride) {
  Moments m(dims);
  m.n = static_cast<double>(count);
  if (count == 0) return m;
  for (std::size_t r = 0; r < count; ++r)
    for (std::size_t k = 0; k < dims; ++k) m.mean[k] += rows[r * stride + k];
  for (std::size_t k = 0; k < dims; ++k) m.mean[k] /= m.n;
  for (std::size_t r = 0; r < count; ++r)
    for (std::size_t k = 0; k < dims; ++k) {
      const double d = rows[r * stride + k] - m.mean[k];
      m.m2[k] += d * d;
    }
  return m;
}

}  // namespace

Moments rotation_moments(const ClipArrays& a, int joints) {
  const std::size_t dims = static_cast<std::size_t>(joints) * 4;
  return moments_of(a.rotations.data(), a.rotations.size() / dims, dims, dims);
}

Moments root_velocity_moments(const ClipArrays& a, double frame_time) {
  const std::size_t F = a.root.size() / 3;
  std::vector<double> v;
  for (std::size_t f = 0; f + 1 < F; ++f)
    for (int k = 0; k < 3; ++k) v.push_back((a.root[(f + 1) * 3 + k] - a.root[f * 3 + k]) / frame_time);
  return moments_of(v.data(), v.size() / 3, 3, 3);
}

}  // namespace stylefill::dataset
