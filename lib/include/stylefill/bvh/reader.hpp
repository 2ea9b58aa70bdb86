#pragma once
// BVH reader. Accepts any whitespace (spaces, tabs, CR/LF), 0–6 channels per joint
// in any order, End Sites, and refuses everything else with file:line:column and a
// reason. No recursion (nesting depth is bounded by ReaderLimits, not by the stack)
// and no allocation from an untrusted count before checking it against the input size.

#include <string>
#include <string_view>

#include "stylefill/bvh/document.hpp"

namespace stylefill::bvh {

// Hard limits that keep hostile files from exhausting memory or time.
struct ReaderLimits {
  std::size_t max_file_bytes = std::size_t{1} << 30;  // 1 GiB
  int max_joints = 4096;
  int max_depth = 256;            // nesting depth of ROOT/JOINT/End Site blocks
  std::size_t max_token_bytes = 256;  // names and numbers
  // OFFSET and channel values within ±max_abs_value: larger numbers are not motion
  // data, and their squares overflow the transfer's power sums to infinity.
  double max_abs_value = 1e9;
  // Frame Time at least this (10,000 frames per second): the transfer's windows are
  // seconds long, so a higher rate would make every window millions of frames.
  double min_frame_time = 1e-4;
  // Frames x channels of one clip: 2^24 values, 128 MiB as doubles (e.g. 35 minutes of
  // a 132-channel skeleton at 60 fps), checked before the frames are read.
  std::size_t max_values = std::size_t{1} << 24;
  // Refuse joint names that would not come back as they are (whitespace, '{', bytes
  // outside printable ASCII, over 128 bytes; joint_name_problem). Import sets it; reading
  // a stored corpus does not, so that corpora imported under other rules stay readable.
  bool storable_joint_names = false;
};

// Parses BVH text. `source` names the input in error messages.
Result<BvhDocument> read_bvh(std::string_view text, std::string source,
                             const ReaderLimits& limits = {});

// Reads and parses a regular file, streaming it through a 1 MiB window: memory does
// not grow with the file's size, only with the clip it holds.
Result<BvhDocument> read_bvh_file(const std::string& path, const ReaderLimits& limits = {});

}  // namespace stylefill::bvh
