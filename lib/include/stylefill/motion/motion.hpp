#pragma once
// The spectral view of a clip (paper §4: "all DOF of the skeleton except for
// translation and rotation of the root node in the ground plane"). A Motion holds
// the DOFs the spectral engine transforms as continuous signals [dof][frame], and
// keeps everything else aside so that compose(decompose(a)) reproduces `a`:
//  - the root path: the world ground-plane position and the heading (yaw about the
//    world up axis) of the motion root, never touched by a transfer;
//  - fixed channels: constant position channels and the channels of the motion
//    root's ancestors, copied verbatim.
// Every rotation channel below the motion root is a DOF, constant or not, so clips
// of one skeleton share their rotation DOFs.
// The motion root is the first joint (depth-first) with a non-constant channel; its
// ancestors are constant by definition (Bandai-Namco's joint_Root, for example).

#include <Eigen/Geometry>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "stylefill/motion/animation.hpp"

namespace stylefill::motion {

// How a joint with three rotation channels becomes DOFs.
enum class RotationDofs {
  // R = R_ref · exp(v): the three components of v (degrees) around a per-joint
  // reference orientation shared by every clip of the job (default). Free of gimbal
  // lock: Bandai's spines sit at X ≈ 90° in Z X Y order, where Euler Z and Y swing
  // ±50° against each other and per-DOF spectra stop meaning anything.
  log_map,
  euler,  // the three Euler channels, continuous (Euler filter)
};

// Settings of the DOF split. Defaults fit BVH (Y up).
struct MotionSettings {
  int up_axis = 1;                 // world up: 0=X, 1=Y, 2=Z
  double constant_epsilon = 1e-9;  // a channel whose range is within this is kept aside
  RotationDofs rotations = RotationDofs::log_map;
};

// Per-joint reference orientations for RotationDofs::log_map. Clips compared or
// transferred together must be decomposed with the same reference.
struct RotationReference {
  std::vector<Eigen::Quaterniond> joint;  // local rotation per joint
};
using RotationReferencePtr = std::shared_ptr<const RotationReference>;

// The mean local rotation of every joint over all frames of `clips` (sign-aligned
// quaternion average, normalised; deterministic for a given clip order). The clips
// must share one skeleton layout.
RotationReferencePtr rotation_reference(std::span<const Animation* const> clips);

// rotation_reference built one clip at a time, for corpora too large to hold at once:
// add() the clips in the order rotation_reference would see them and finish() gives
// the same bits. Clips whose joint count differs from the first one's are skipped.
class RotationReferenceBuilder {
 public:
  // The running sums after some add()s: a builder made from a saved State and given the
  // clips that follow gives the bits of one that saw every clip (the analysis cache
  // keeps it, so a fill after an import reads only the new clips).
  struct State {
    int joints = -1;  // -1: no clip added yet
    std::vector<Eigen::Vector4d> sum, first;  // per joint: hemisphere-aligned sum, first quaternion
    std::vector<char> have_first;
  };
  RotationReferenceBuilder() = default;
  explicit RotationReferenceBuilder(State state) : s_(std::move(state)) {}
  void add(const Animation& clip);
  RotationReferencePtr finish() const;
  const State& state() const { return s_; }

 private:
  State s_;
};

enum class DofKind {
  rotation,     // one rotation channel of a joint, degrees, unwrapped (continuous)
  rotation_log, // one component (channel = 0/1/2) of a joint's log map around its reference, degrees
  translation,  // one animated position channel of a non-root joint, length units
  root_height,  // world height of the motion root, length units
  root_tilt,    // one of two components of the root's tilt (swing away from up), degrees
};

struct DofInfo {
  DofKind kind = DofKind::rotation;
  int joint = -1;    // joint index in the skeleton
  int channel = -1;  // channel index for rotation/translation; tilt component (0/1) otherwise
  std::string label(const Skeleton& sk) const;  // "Hips.Zrotation", "Hips.tilt0", "Hips.height"
  bool operator==(const DofInfo&) const = default;  // the same DOF (two layouts agree when their vectors are equal)
};

struct Motion {
  SkeletonPtr skeleton;
  double frame_time = 0.0;
  int frame_count = 0;
  MotionSettings settings;

  std::vector<DofInfo> dofs;
  std::vector<double> values;  // [dof][frame]: what the spectral engine sees

  // Kept aside.
  int root_joint = -1;                // the motion root, -1 if nothing moves
  bool root_has_rotation = false;     // the root's 3 rotation channels are animated
  bool root_has_translation = false;  // the root's 3 position channels are animated
  std::vector<double> path_a, path_b; // world ground-plane coordinates per frame
  std::vector<double> heading;        // yaw about up, degrees, unwrapped, per frame
  std::vector<int> fixed_channels;    // channels copied verbatim
  // Their values: fixed_channels[k]'s are fixed_values[fixed_begin[k], fixed_begin[k + 1]),
  // one per frame, or a single one when every frame holds exactly its bits (a bone offset
  // written out per frame: most fixed channels, about half of a clip's numbers).
  std::vector<double> fixed_values;
  std::vector<std::size_t> fixed_begin{0};  // fixed_channels.size() + 1 entries
  double fixed_value(std::size_t k, int frame) const {
    const std::size_t b = fixed_begin[k];
    return fixed_values[fixed_begin[k + 1] - b == 1 ? b : b + static_cast<std::size_t>(frame)];
  }
  // Appends fixed channel `channel` with its per-frame `values` (stored once if constant).
  void add_fixed(int channel, std::span<const double> values);
  std::vector<double> raw_first_frame;  // channel values at frame 0 (seeds the Euler filter)
  RotationReferencePtr reference;       // for rotation_log DOFs

  int dof_count() const { return static_cast<int>(dofs.size()); }
  std::span<double> dof(int d) {
    return {values.data() + static_cast<std::size_t>(d) * frame_count, static_cast<std::size_t>(frame_count)};
  }
  std::span<const double> dof(int d) const {
    return {values.data() + static_cast<std::size_t>(d) * frame_count, static_cast<std::size_t>(frame_count)};
  }
};

// Splits a clip into DOF signals and the parts kept aside. Fails when the motion
// root's channels cannot be separated (it must have 0 or 3 position channels and 0
// or 3 distinct rotation axes).
// With RotationDofs::log_map and no `reference`, the clip's own mean is used.
Result<Motion> decompose(const Animation& anim, const MotionSettings& settings = {},
                         RotationReferencePtr reference = nullptr);

// Whether a Motion's parts agree with its skeleton as decompose makes them: the DOF
// layout, the fixed channels, every size compose and the transfer index by, and the
// reference when there are log-map DOFs. For a Motion read from elsewhere (the analysis
// cache); decompose's own output always passes.
Status validate(const Motion& m);

// Rebuilds channel values from (possibly transformed) DOF signals and the kept-aside
// parts. Rotation channels come out continuous (not wrapped to ±180°).
Animation compose(const Motion& motion);

}  // namespace stylefill::motion
