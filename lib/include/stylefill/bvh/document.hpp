#pragma once
// The offline tier: a BVH file as parsed, before any interpretation. Joints are
// kept in file order (which is depth-first), each with its parent index, so the
// tree needs no recursion to walk. The runtime tier (motion/) never includes this.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "stylefill/base/result.hpp"
#include "stylefill/bvh/channel.hpp"

namespace stylefill::bvh {

using Vec3 = std::array<double, 3>;

// A ROOT or JOINT. `end_site` holds the End Site offset when the joint has one.
struct BvhJoint {
  std::string name;
  int parent = -1;                // index into BvhDocument::joints, -1 for the root
  Vec3 offset{0, 0, 0};
  std::vector<Channel> channels;  // in file order
  std::optional<Vec3> end_site;
  int line = 0;                   // where the joint was declared, for messages
};

// A whole BVH file. `frames` is row-major [frame][channel] in the channel order of
// the joints (depth-first), exactly as the MOTION section lists it.
struct BvhDocument {
  std::string source;             // file name used in error messages
  std::vector<BvhJoint> joints;   // depth-first: parent < child
  double frame_time = 0.0;        // seconds per frame, > 0
  int frame_count = 0;
  std::vector<double> frames;

  int channel_count() const;
  // Checks the structural invariants the reader guarantees, for documents built
  // in code: parents precede children, one root, unique non-empty names, frame data size,
  // finite values, positive frame time, at most 3 of each channel kind per joint.
  Status validate() const;
};

// Why a joint name cannot be stored and written back byte for byte, e.g. "contains
// whitespace"; "" when it can. A name is 1 to 128 bytes of printable ASCII without
// whitespace or '{' (our reader ends a name at a '{'; other readers split at blanks).
// Path syntax (': . / [ ] \\', as in "mixamorig:Hips") is fine: see portable_joint_name.
std::string joint_name_problem(std::string_view name);
// The error message for a name with that problem, saying what to do.
std::string joint_name_message(std::string_view name, const std::string& why);

}  // namespace stylefill::bvh
