#include "stylefill/motion/motion.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstdint>
#include <cmath>
#include <functional>
#include <numbers>

#include "stylefill/motion/euler.hpp"
#include "stylefill/motion/fk.hpp"
#include "stylefill/base/dmath.hpp"
#include "stylefill/motion/angle_axis.hpp"

namespace stylefill::motion {

namespace {


bool is_constant(std::span<const double> s, double eps) {
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  return *hi - *lo <= eps;
}


// World rotation and position of joint j's parent at frame 0 (the motion root's
// ancestors are constant, so frame 0 stands for every frame).
void parent_transform(const Animation& anim, int j, Eigen::Matrix3d& R, Eigen::Vector3d& p) {
  R.setIdentity();
  p.setZero();
  std::vector<int> chain;
  for (int a = anim.skeleton->parent(j); a >= 0; a = anim.skeleton->parent(a)) chain.push_back(a);
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    p = R * local_translation(anim, *it, 0) + p;
    R = R * local_rotation(anim, *it, 0);
  }
}

// Heading (yaw about `up`) and tilt (log map of the rest, two components across up)
// of a world rotation: W = R_up(heading) · exp(tilt).
void split_heading(const Eigen::Matrix3d& W, int up, double& heading_deg, Eigen::Vector2d& tilt_deg) {
  const Eigen::Quaterniond q(W);
  heading_deg = 2.0 * dmath::atan2(q.vec()[up], q.w()) * kDeg;
  const Eigen::Matrix3d S = axis_rotation(up, -heading_deg) * W;
  const Eigen::AngleAxisd aa = to_angle_axis(S);
  const Eigen::Vector3d v = aa.axis() * aa.angle() * kDeg;
  tilt_deg = {v[(up + 1) % 3], v[(up + 2) % 3]};
}

Eigen::Matrix3d join_heading(int up, double heading_deg, const Eigen::Vector2d& tilt_deg) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  v[(up + 1) % 3] = tilt_deg[0];
  v[(up + 2) % 3] = tilt_deg[1];
  const double angle = v.norm();
  const Eigen::Matrix3d S =
      angle > 0 ? angle_axis_matrix(angle / kDeg, v / angle) : Eigen::Matrix3d::Identity();
  return axis_rotation(up, heading_deg) * S;
}

}  // namespace

void Motion::add_fixed(int channel, std::span<const double> v) {
  assert(static_cast<int>(v.size()) == frame_count && fixed_begin.size() == fixed_channels.size() + 1);
  fixed_channels.push_back(channel);
  // The same bits, not the same value: -0.0 == +0.0, and compose must give back each.
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  const bool constant = std::all_of(v.begin(), v.end(), [&](double x) { return bits(x) == bits(v.front()); });
  if (constant && !v.empty())
    fixed_values.push_back(v.front());
  else
    fixed_values.insert(fixed_values.end(), v.begin(), v.end());
  fixed_begin.push_back(fixed_values.size());
}

std::string DofInfo::label(const Skeleton& sk) const {
  const std::string& name = sk.joint(joint).name;
  switch (kind) {
    case DofKind::rotation:
    case DofKind::translation: return name + "." + std::string(bvh::channel_name(sk.channel(channel)));
    case DofKind::rotation_log: return name + ".log" + std::to_string(channel);
    case DofKind::root_height: return name + ".height";
    case DofKind::root_tilt: return name + ".tilt" + std::to_string(channel);
  }
  return name;
}

void RotationReferenceBuilder::add(const Animation& clip) {
  const int J = clip.skeleton->joint_count();
  if (s_.joints < 0) {
    s_.joints = J;
    s_.sum.assign(J, Eigen::Vector4d::Zero());
    s_.first.assign(J, Eigen::Vector4d::Zero());
    s_.have_first.assign(J, 0);
  }
  if (J != s_.joints) return;
  // Joints are independent; each sums its frames in clip order, so any thread count
  // gives the same bits.
#pragma omp parallel for schedule(dynamic)
  for (int j = 0; j < J; ++j) {
    for (int f = 0; f < clip.frame_count; ++f) {
      Eigen::Vector4d q = Eigen::Quaterniond(local_rotation(clip, j, f)).coeffs();
      if (!s_.have_first[j]) {
        s_.first[j] = q;
        s_.have_first[j] = 1;
      }
      if (q.dot(s_.first[j]) < 0) q = -q;  // one hemisphere
      s_.sum[j] += q;
    }
  }
}

RotationReferencePtr RotationReferenceBuilder::finish() const {
  auto ref = std::make_shared<RotationReference>();
  if (s_.joints < 0) return ref;
  ref->joint.assign(s_.joints, Eigen::Quaterniond::Identity());
  for (int j = 0; j < s_.joints; ++j)
    if (s_.sum[j].norm() > 0) ref->joint[j] = Eigen::Quaterniond(Eigen::Vector4d(s_.sum[j] / s_.sum[j].norm()));
  return ref;
}

RotationReferencePtr rotation_reference(std::span<const Animation* const> clips) {
  RotationReferenceBuilder b;
  for (const Animation* a : clips) b.add(*a);
  return b.finish();
}

namespace {

// A motion root with animated positions needs all three; with animated rotations, three
// on distinct axes (the root path and the tilt are built from them).
Status check_root(const Skeleton& sk, int r, bool translation, bool rotation) {
  if (r < 0) return {};
  const JointChannels jc = joint_channels(sk, r);
  if (translation && jc.position_count != 3)
    return make_error(ErrorCode::validation, "motion root '" + sk.joint(r).name + "' must have all three position channels");
  if (rotation && !jc.euler3)
    return make_error(ErrorCode::validation,
                      "motion root '" + sk.joint(r).name + "' must have three rotation channels on distinct axes");
  return {};
}

// The DOFs of a clip whose motion root is `r` (-1: nothing moves), in decompose's order:
// the root's height and tilt when its positions / rotations are animated, then every
// joint below the root: all rotation channels (constant ones too, so every clip of a
// skeleton has the same rotation DOFs and a style can move a joint the target holds
// still), as a log map or Euler angles, and its position channels that `animated` says
// vary. `covered[c]` is set for every channel the DOFs or the root path reproduce.
std::vector<DofInfo> dof_layout(const Skeleton& sk, int r, bool root_translation, bool root_rotation,
                                RotationDofs rotations, const std::function<bool(int)>& animated,
                                std::vector<bool>& covered) {
  std::vector<DofInfo> dofs;
  covered.assign(static_cast<std::size_t>(sk.channel_count()), false);
  if (r >= 0) {
    const JointChannels jc = joint_channels(sk, r);
    if (root_translation) {
      for (int a = 0; a < 3; ++a) covered[jc.position[a]] = true;
      dofs.push_back({DofKind::root_height, r, 0});
    }
    if (root_rotation) {
      for (int c : jc.rotations) covered[c] = true;
      dofs.push_back({DofKind::root_tilt, r, 0});
      dofs.push_back({DofKind::root_tilt, r, 1});
    }
  }
  std::vector<bool> above_root(sk.joint_count(), false);
  for (int a = r; a >= 0; a = sk.parent(a)) above_root[a] = true;
  for (int j = 0; j < sk.joint_count(); ++j) {
    if (above_root[j]) continue;
    const JointChannels jc = joint_channels(sk, j);
    if (r >= 0 && jc.euler3 && rotations == RotationDofs::log_map) {
      for (int c : jc.rotations) covered[c] = true;
      for (int k = 0; k < 3; ++k) dofs.push_back({DofKind::rotation_log, j, k});
    } else if (r >= 0) {
      for (int c : jc.rotations) {
        covered[c] = true;
        dofs.push_back({DofKind::rotation, j, c});
      }
    }
    for (int a = 0; a < 3; ++a)
      if (jc.position[a] >= 0 && animated(jc.position[a])) {
        covered[jc.position[a]] = true;
        dofs.push_back({DofKind::translation, j, jc.position[a]});
      }
  }
  return dofs;
}

}  // namespace

Status validate(const Motion& m) {
  auto bad = [](const std::string& why) { return make_error(ErrorCode::validation, "motion: " + why); };
  if (!m.skeleton) return bad("no skeleton");
  const Skeleton& sk = *m.skeleton;
  const int J = sk.joint_count(), C = sk.channel_count(), F = m.frame_count;
  if (F <= 0 || !(m.frame_time > 0) || !std::isfinite(m.frame_time)) return bad("no frames, or a bad frame time");
  if (m.settings.up_axis < 0 || m.settings.up_axis > 2) return bad("up axis must be 0, 1 or 2");
  if (m.settings.rotations != RotationDofs::log_map && m.settings.rotations != RotationDofs::euler)
    return bad("unknown rotation DOFs");
  if (m.root_joint < -1 || m.root_joint >= J) return bad("the motion root is not a joint of the skeleton");
  if (m.root_joint < 0 && (m.root_has_translation || m.root_has_rotation)) return bad("an animated root without a root");
  // decompose's motion root is the first joint with an animated channel: it always moves.
  if (m.root_joint >= 0 && !m.root_has_translation && !m.root_has_rotation) return bad("a motion root that moves nothing");
  SF_TRY(check_root(sk, m.root_joint, m.root_has_translation, m.root_has_rotation));
  std::vector<bool> translated(static_cast<std::size_t>(C), false);
  for (const DofInfo& d : m.dofs)
    if (d.kind == DofKind::translation && d.channel >= 0 && d.channel < C) translated[d.channel] = true;
  std::vector<bool> covered;
  const std::vector<DofInfo> layout = dof_layout(sk, m.root_joint, m.root_has_translation, m.root_has_rotation,
                                                 m.settings.rotations, [&](int c) { return translated[c]; }, covered);
  if (m.dofs != layout) return bad("the DOFs are not those of the skeleton and its motion root");
  std::vector<int> fixed;
  for (int c = 0; c < C; ++c)
    if (!covered[c]) fixed.push_back(c);
  if (m.fixed_channels != fixed) return bad("the fixed channels are not the channels the DOFs leave");
  if (m.fixed_begin.size() != fixed.size() + 1 || m.fixed_begin.front() != 0 ||
      m.fixed_begin.back() != m.fixed_values.size())
    return bad("the fixed values do not match the fixed channels");
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    if (m.fixed_begin[k + 1] < m.fixed_begin[k]) return bad("the fixed values do not match the fixed channels");
    const std::size_t n = m.fixed_begin[k + 1] - m.fixed_begin[k];
    if (n != 1 && n != static_cast<std::size_t>(F)) return bad("a fixed channel has neither one value nor one per frame");
  }
  const auto frames = static_cast<std::size_t>(F);
  if (m.values.size() != m.dofs.size() * frames) return bad("the DOF values are not one per DOF and frame");
  if (m.path_a.size() != (m.root_has_translation ? frames : 0) || m.path_b.size() != m.path_a.size())
    return bad("the root path does not match the root's translation");
  if (m.heading.size() != (m.root_has_rotation ? frames : 0)) return bad("the heading does not match the root's rotation");
  if (m.raw_first_frame.size() != static_cast<std::size_t>(C)) return bad("the first frame is not one value per channel");
  const auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  if (!finite(m.values) || !finite(m.path_a) || !finite(m.path_b) || !finite(m.heading) || !finite(m.fixed_values) ||
      !finite(m.raw_first_frame))
    return bad("a value is not finite");
  const bool any_log =
      std::any_of(m.dofs.begin(), m.dofs.end(), [](const DofInfo& d) { return d.kind == DofKind::rotation_log; });
  if (any_log && (!m.reference || static_cast<int>(m.reference->joint.size()) != J))
    return bad("log-map DOFs without a rotation reference of the skeleton");
  return {};
}

namespace {

// The root's DOFs: its height and the path on the ground plane (translation), its
// heading and the two tilt angles (rotation), in the parent's frame; none for a
// clip whose root does not move.
void decompose_root(const Animation& anim, int up, Motion& m) {
  const Skeleton& sk = *anim.skeleton;
  const int F = anim.frame_count;
  if (m.root_joint >= 0 && (m.root_has_translation || m.root_has_rotation)) {
    const int r = m.root_joint;
    const JointChannels jc = joint_channels(sk, r);
    Eigen::Matrix3d Rp;
    Eigen::Vector3d pp;
    parent_transform(anim, r, Rp, pp);
    const int a_axis = (up + 1) % 3, b_axis = (up + 2) % 3;
    int d = 0;
    if (m.root_has_translation) {
      m.path_a.resize(F);
      m.path_b.resize(F);
      auto height = m.dof(d++);
      for (int f = 0; f < F; ++f) {
        const Eigen::Vector3d P = Rp * local_translation(anim, r, f) + pp;
        m.path_a[f] = P[a_axis];
        m.path_b[f] = P[b_axis];
        height[f] = P[up];
      }
    }
    if (m.root_has_rotation) {
      m.heading.resize(F);
      auto t0 = m.dof(d), t1 = m.dof(d + 1);
      for (int f = 0; f < F; ++f) {
        double h;
        Eigen::Vector2d tilt;
        split_heading(Rp * local_rotation(anim, r, f), up, h, tilt);
        // Adding 360° to the heading leaves R_up(heading) unchanged, so the tilt stands.
        m.heading[f] = f == 0 ? h : unwrap_near(h, m.heading[f - 1]);
        t0[f] = tilt[0];
        t1[f] = tilt[1];
      }
    }
  }
}

// Log-map rotations around the reference (the clip's own mean if none is given),
// continuous across the 180° shell.
Status decompose_log_rotations(const Animation& anim, RotationReferencePtr reference, Motion& m) {
  const Skeleton& sk = *anim.skeleton;
  const int F = anim.frame_count;
  bool any_log = false;
  for (const DofInfo& info : m.dofs) any_log |= info.kind == DofKind::rotation_log;
  if (any_log) {
    if (!reference) {
      const Animation* self[] = {&anim};
      reference = rotation_reference(self);
    }
    if (static_cast<int>(reference->joint.size()) != sk.joint_count())
      return make_error(ErrorCode::validation, "rotation reference does not match the skeleton");
    m.reference = reference;
    for (int d = 0; d < m.dof_count(); d += 1) {
      if (m.dofs[d].kind != DofKind::rotation_log || m.dofs[d].channel != 0) continue;
      const int j = m.dofs[d].joint;
      const Eigen::Matrix3d Rt = reference->joint[j].toRotationMatrix().transpose();
      for (int f = 0; f < F; ++f) {
        const Eigen::AngleAxisd aa = to_angle_axis(Eigen::Matrix3d(Rt * local_rotation(anim, j, f)));
        Eigen::Vector3d v = aa.axis() * aa.angle() * kDeg;
        // Continuity across the 180° shell: v and v − 360°·axis are the same rotation.
        if (f > 0 && aa.angle() > 0) {
          const Eigen::Vector3d prev(m.dof(d)[f - 1], m.dof(d + 1)[f - 1], m.dof(d + 2)[f - 1]);
          const Eigen::Vector3d alt = v - 360.0 * aa.axis();
          if ((alt - prev).squaredNorm() < (v - prev).squaredNorm()) v = alt;
        }
        for (int k = 0; k < 3; ++k) m.dof(d + k)[f] = v[k];
      }
    }
  }
  return {};
}

// Translations as they are; joint rotations through an Euler filter for three-axis
// joints, 360° unwrapping otherwise.
void decompose_joints(const Animation& anim, Motion& m) {
  const Skeleton& sk = *anim.skeleton;
  const int F = anim.frame_count;
  for (int d = 0; d < m.dof_count();) {
    const DofInfo& info = m.dofs[d];
    if (info.kind == DofKind::translation) {
      const auto s = anim.channel(info.channel);
      std::copy(s.begin(), s.end(), m.dof(d).begin());
      ++d;
      continue;
    }
    if (info.kind != DofKind::rotation) {
      ++d;
      continue;
    }
    const JointChannels jc = joint_channels(sk, info.joint);
    if (jc.euler3) {
      // Start every clip in the same branch: the principal triple (middle angle within
      // ±90°, all angles within ±180°) of frame 0, so clips of one skeleton compare.
      Eigen::Vector3d prev = matrix_to_euler(jc.order, local_rotation(anim, info.joint, 0), Eigen::Vector3d::Zero());
      for (int f = 0; f < F; ++f) {
        const Eigen::Vector3d e = matrix_to_euler(jc.order, local_rotation(anim, info.joint, f), prev);
        for (int n = 0; n < 3; ++n) m.dof(d + n)[f] = e[n];
        prev = e;
      }
      d += 3;
    } else {
      auto out = m.dof(d);
      const auto s = anim.channel(info.channel);
      out[0] = s[0];
      for (int f = 1; f < F; ++f) out[f] = unwrap_near(s[f], out[f - 1]);
      ++d;
    }
  }
}

// Each rotation signal shifted by whole turns so its mean lies in (−180°, 180°]: the
// same posture then has the same DC in every clip.
void center_rotations(Motion& m) {
  const int F = m.frame_count;
  for (int d = 0; d < m.dof_count(); ++d) {
    if (m.dofs[d].kind != DofKind::rotation) continue;
    auto s = m.dof(d);
    double mean = 0;
    for (double v : s) mean += v / F;
    const double shift = unwrap_near(mean, 0.0) - mean;
    if (shift != 0)
      for (double& v : s) v += shift;
  }
}

}  // namespace

Result<Motion> decompose(const Animation& anim, const MotionSettings& settings, RotationReferencePtr reference) {
  const Skeleton& sk = *anim.skeleton;
  const int F = anim.frame_count;
  const int C = sk.channel_count();
  const int up = settings.up_axis;
  if (up < 0 || up > 2) return make_error(ErrorCode::usage, "up axis must be 0, 1 or 2");
  Motion m;
  m.skeleton = anim.skeleton;
  m.frame_time = anim.frame_time;
  m.frame_count = F;
  m.settings = settings;
  m.raw_first_frame.resize(C);
  for (int c = 0; c < C; ++c) m.raw_first_frame[c] = anim.at(c, 0);

  std::vector<bool> constant(C);
  for (int c = 0; c < C; ++c) constant[c] = is_constant(anim.channel(c), settings.constant_epsilon);
  for (int j = 0; j < sk.joint_count() && m.root_joint < 0; ++j)
    for (int c = sk.channel_begin(j); c < sk.channel_begin(j) + static_cast<int>(sk.channels(j).size()); ++c)
      if (!constant[c]) m.root_joint = j;

  if (m.root_joint >= 0) {
    const int r = m.root_joint;
    const JointChannels jc = joint_channels(sk, r);
    for (int a = 0; a < 3; ++a)
      if (jc.position[a] >= 0 && !constant[jc.position[a]]) m.root_has_translation = true;
    for (int c : jc.rotations)
      if (!constant[c]) m.root_has_rotation = true;
  }
  SF_TRY(check_root(sk, m.root_joint, m.root_has_translation, m.root_has_rotation));
  std::vector<bool> is_dof_channel;  // channels reproduced from DOFs or the path
  m.dofs = dof_layout(sk, m.root_joint, m.root_has_translation, m.root_has_rotation, settings.rotations,
                      [&](int c) { return !constant[c]; }, is_dof_channel);
  for (int c = 0; c < C; ++c)
    if (!is_dof_channel[c]) m.add_fixed(c, anim.channel(c));

  m.values.assign(static_cast<std::size_t>(m.dofs.size()) * F, 0.0);
  decompose_root(anim, up, m);
  SF_TRY(decompose_log_rotations(anim, std::move(reference), m));
  decompose_joints(anim, m);
  center_rotations(m);
  return m;
}

Animation compose(const Motion& m) {
  const Skeleton& sk = *m.skeleton;
  const int F = m.frame_count;
  const int up = m.settings.up_axis;
  Animation anim;
  anim.skeleton = m.skeleton;
  anim.frame_time = m.frame_time;
  anim.frame_count = F;
  anim.values.assign(static_cast<std::size_t>(sk.channel_count()) * F, 0.0);
  for (std::size_t k = 0; k < m.fixed_channels.size(); ++k) {
    const auto out = anim.channel(m.fixed_channels[k]);
    for (int f = 0; f < F; ++f) out[f] = m.fixed_value(k, f);
  }
  int height_dof = -1, tilt_dof = -1;
  for (int d = 0; d < m.dof_count(); ++d) {
    const DofInfo& info = m.dofs[d];
    if (info.kind == DofKind::rotation || info.kind == DofKind::translation) {
      const auto s = m.dof(d);
      std::copy(s.begin(), s.end(), anim.channel(info.channel).begin());
    } else if (info.kind == DofKind::rotation_log && info.channel == 0) {
      const int j = info.joint;
      const JointChannels jc = joint_channels(sk, j);
      const Eigen::Matrix3d Rref = m.reference->joint[j].toRotationMatrix();
      Eigen::Vector3d prev(m.raw_first_frame[jc.rotations[0]], m.raw_first_frame[jc.rotations[1]],
                           m.raw_first_frame[jc.rotations[2]]);
      for (int f = 0; f < F; ++f) {
        const Eigen::Vector3d v(m.dof(d)[f], m.dof(d + 1)[f], m.dof(d + 2)[f]);
        const double angle = v.norm();
        const Eigen::Matrix3d E =
            angle > 0 ? angle_axis_matrix(angle / kDeg, v / angle) : Eigen::Matrix3d::Identity();
        const Eigen::Vector3d e = matrix_to_euler(jc.order, Rref * E, prev);
        for (int n = 0; n < 3; ++n) anim.channel(jc.rotations[n])[f] = e[n];
        prev = e;
      }
    } else if (info.kind == DofKind::root_height) {
      height_dof = d;
    } else if (info.kind == DofKind::root_tilt && info.channel == 0) {
      tilt_dof = d;
    }
  }
  if (m.root_joint >= 0 && (m.root_has_translation || m.root_has_rotation)) {
    const int r = m.root_joint;
    const JointChannels jc = joint_channels(sk, r);
    Eigen::Matrix3d Rp;
    Eigen::Vector3d pp;
    parent_transform(anim, r, Rp, pp);  // ancestors are fixed channels, already filled
    const int a_axis = (up + 1) % 3, b_axis = (up + 2) % 3;
    if (m.root_has_translation) {
      const auto height = m.dof(height_dof);
      for (int f = 0; f < F; ++f) {
        Eigen::Vector3d P;
        P[a_axis] = m.path_a[f];
        P[b_axis] = m.path_b[f];
        P[up] = height[f];
        const Eigen::Vector3d t = Rp.transpose() * (P - pp);
        for (int a = 0; a < 3; ++a) anim.channel(jc.position[a])[f] = t[a];
      }
    }
    if (m.root_has_rotation) {
      const auto t0 = m.dof(tilt_dof), t1 = m.dof(tilt_dof + 1);
      Eigen::Vector3d prev(m.raw_first_frame[jc.rotations[0]], m.raw_first_frame[jc.rotations[1]],
                           m.raw_first_frame[jc.rotations[2]]);
      for (int f = 0; f < F; ++f) {
        const Eigen::Matrix3d W = join_heading(up, m.heading[f], {t0[f], t1[f]});
        const Eigen::Vector3d e = matrix_to_euler(jc.order, Rp.transpose() * W, prev);
        for (int n = 0; n < 3; ++n) anim.channel(jc.rotations[n])[f] = e[n];
        prev = e;
      }
    }
  }
  return anim;
}

}  // namespace stylefill::motion
