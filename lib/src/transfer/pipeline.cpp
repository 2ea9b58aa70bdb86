#include "stylefill/transfer/pipeline.hpp"

#include <cmath>

#include "stylefill/motion/fk.hpp"

namespace stylefill::transfer {

Result<ClipResult> stylize_clip(const motion::Animation& target, const StyleDb& db, const TransferSettings& settings,
                                const spectral::FftPlans& plans, Workspace& workspace) {
  SF_ASSIGN(motion::Motion m, motion::decompose(target, settings.motion, db.reference()));
  StylizeOutcome out = stylize(m, db, settings, plans, workspace);
  ClipResult r;
  r.usage = std::move(out.usage);
  double change = 0;
  for (std::size_t i = 0; i < m.values.size(); ++i) change += std::abs(out.motion.values[i] - m.values[i]);
  r.metrics.mean_abs_dof_change = m.values.empty() ? 0.0 : change / m.values.size();
  for (double v : out.motion.values)
    if (!std::isfinite(v))
      return make_error(ErrorCode::internal, "the transfer produced a non-finite value (please report this clip)");
  r.animation = motion::compose(out.motion);

  SF_ASSIGN(const std::vector<Leg> legs, find_legs(*target.skeleton, settings.feet));
  const Contacts contacts = detect_contacts(target, legs, settings.feet);
  const double H = motion::skeleton_height(target);
  r.metrics.legs = static_cast<int>(legs.size());
  r.metrics.contact_frames = contacts.frames_planted();
  r.metrics.skate_input = foot_skate(target, contacts, H, settings.feet.up_axis);
  r.metrics.skate_raw = foot_skate(r.animation, contacts, H, settings.feet.up_axis);
  if (settings.foot_cleanup) r.metrics.legs_skipped = remove_foot_sliding(r.animation, contacts, settings.feet);
  r.metrics.skate_clean = foot_skate(r.animation, contacts, H, settings.feet.up_axis);

  // The root path must not move (the engine never sees it); check, do not assume.
  SF_ASSIGN(const motion::Motion back, motion::decompose(r.animation, settings.motion, db.reference()));
  for (std::size_t f = 0; f < back.path_a.size() && f < m.path_a.size(); ++f)
    r.metrics.max_root_path_deviation =
        std::max({r.metrics.max_root_path_deviation, std::abs(back.path_a[f] - m.path_a[f]),
                  std::abs(back.path_b[f] - m.path_b[f])});
  return r;
}

}  // namespace stylefill::transfer
