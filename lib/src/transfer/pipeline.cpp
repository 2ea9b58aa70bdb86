#include "stylefill/transfer/pipeline.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "stylefill/motion/fk.hpp"

namespace stylefill::transfer {

Result<PreparedTarget> prepare_target(std::shared_ptr<const motion::Animation> target, const TransferSettings& settings,
                                      const motion::RotationReferencePtr& reference,
                                      std::shared_ptr<const motion::Motion> decomposed,
                                      const spectral::FftPlans* plans, SpectrumCache* spectra) {
  PreparedTarget t;
  if (!decomposed) {
    SF_ASSIGN(motion::Motion m, motion::decompose(*target, settings.motion, reference));
    decomposed = std::make_shared<const motion::Motion>(std::move(m));
  }
  t.motion = std::move(decomposed);
  SF_ASSIGN(t.legs, find_legs(*target->skeleton, settings.feet));
  for (const Leg& leg : t.legs) t.fk_joints.push_back(leg.foot);
  if (t.motion->root_joint >= 0) t.fk_joints.push_back(t.motion->root_joint);
  const std::vector<Eigen::Vector3d> positions = motion::world_positions(*target, t.fk_joints);
  t.contacts = detect_contacts(*target, t.legs, settings.feet, positions);
  t.height = motion::skeleton_height(*target);
  t.skate = foot_skate(*target, t.contacts, t.height, settings.feet.up_axis, positions);
  const int J = target->skeleton->joint_count(), root = t.motion->root_joint;
  if (root >= 0)
    for (int f = 0; f < target->frame_count; ++f) t.root_path.push_back(positions[static_cast<std::size_t>(f) * J + root]);
  t.skeleton = target->skeleton;
  t.frame_count = target->frame_count;
  // Only core and segmented read whole-clip target spectra (TargetAnalysis).
  if (plans && (settings.method == Method::core || settings.method == Method::segmented)) {
    const motion::Motion& m = *t.motion;
    if (!plans->find(m.frame_count))
      return make_error(ErrorCode::internal, "prepare_target: no FFT plan for the target's length");
    if (spectra) t.spectrum = spectra->find(t.motion, m.dofs);
    if (t.spectrum && !t.spectrum->has_phases()) t.spectrum = nullptr;  // a database's: a target needs its phases
    if (!t.spectrum) {
      spectral::FftScratch scratch(m.frame_count);
      t.spectrum = std::make_shared<const ClipSpectrum>(clip_spectrum(m, m.dofs, *plans, scratch));
      if (spectra) spectra->put(t.motion, m.dofs, t.spectrum);
    }
    if (settings.method == Method::segmented) {
      t.change_points = motion::change_points(m, settings.segments);
      t.segments = settings.segments;
    }
  }
  return t;
}

TargetAnalysis PreparedTarget::analysis() const {
  TargetAnalysis a;
  a.spectrum = spectrum.get();
  a.change_points = change_points ? &*change_points : nullptr;
  a.segments = segments;
  return a;
}

Result<ClipResult> stylize_clip(const PreparedTarget& t, const StyleDb& db, const TransferSettings& settings,
                                const spectral::FftPlans& plans, Workspace& workspace, const CoreBlend* blend) {
  const motion::Motion& m = *t.motion;
  if (m.reference != db.reference())
    return make_error(ErrorCode::internal, "the target was decomposed around another rotation reference than the "
                                           "style database for '" + db.style() + "'");
  TargetAnalysis analysis = t.analysis();
  analysis.blend = blend;
  SF_ASSIGN(StylizeOutcome out, stylize(m, db, settings, plans, workspace, analysis));
  ClipResult r;
  r.usage = std::move(out.usage);
  double change = 0;
  for (std::size_t i = 0; i < m.values.size(); ++i) change += std::abs(out.motion.values[i] - m.values[i]);
  r.metrics.mean_abs_dof_change = m.values.empty() ? 0.0 : change / m.values.size();
  for (double v : out.motion.values)
    if (!std::isfinite(v))
      return make_error(ErrorCode::internal, "the transfer produced a non-finite value (please report this clip)");
  r.animation = motion::compose(out.motion);

  // One FK per state of the output (raw, cleaned), of the joints read after it (the
  // feet and the motion root: fk_joints). The input's is prepared.
  const int up = settings.feet.up_axis;
  r.metrics.legs = static_cast<int>(t.legs.size());
  r.metrics.contact_frames = t.contacts.frames_planted();
  r.metrics.skate_input = t.skate;
  std::vector<Eigen::Vector3d> pos_out = motion::world_positions(r.animation, t.fk_joints);
  r.metrics.skate_raw = foot_skate(r.animation, t.contacts, t.height, up, pos_out);
  if (settings.foot_cleanup) {
    const FootCleanup cleanup = remove_foot_sliding(r.animation, t.contacts, settings.feet, pos_out);
    r.metrics.legs_skipped = cleanup.legs_skipped;
    r.metrics.max_foot_lift = cleanup.max_foot_lift;
    pos_out = motion::world_positions(r.animation, t.fk_joints);
    r.metrics.skate_clean = foot_skate(r.animation, t.contacts, t.height, up, pos_out);
  } else {
    r.metrics.skate_clean = r.metrics.skate_raw;
  }

  // The root path must not move (the engine never sees it); check, do not assume: the
  // motion root's ground-plane position, input against output.
  if (m.root_joint >= 0 && m.root_has_translation) {
    const int J = t.skeleton->joint_count(), a = (m.settings.up_axis + 1) % 3, b = (m.settings.up_axis + 2) % 3;
    assert(static_cast<int>(t.root_path.size()) == t.frame_count);
    for (int f = 0; f < t.frame_count; ++f) {
      const Eigen::Vector3d& p = t.root_path[f];
      const Eigen::Vector3d& q = pos_out[static_cast<std::size_t>(f) * J + m.root_joint];
      r.metrics.max_root_path_deviation =
          std::max({r.metrics.max_root_path_deviation, std::abs(q[a] - p[a]), std::abs(q[b] - p[b])});
    }
  }
  return r;
}

Result<ClipResult> stylize_clip(const motion::Animation& target, const StyleDb& db, const TransferSettings& settings,
                                const spectral::FftPlans& plans, Workspace& workspace) {
  SF_ASSIGN(const PreparedTarget t,
            prepare_target(std::make_shared<const motion::Animation>(target), settings, db.reference()));
  return stylize_clip(t, db, settings, plans, workspace);
}

}  // namespace stylefill::transfer
