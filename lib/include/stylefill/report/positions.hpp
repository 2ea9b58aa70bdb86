#pragma once
// Compact joint positions for display in the HTML report. World positions are
// quantized on a per-clip grid (origin = the clip's bounding-box minimum, step =
// max(height / kStepsPerHeight, extent / 65535)), stored as uint16 frame-to-frame
// differences (mod 2^16, so decoding is exact whatever the data), [frame][joint][xyz],
// little-endian, zlib-compressed and base64-encoded. The page decodes them with
// DecompressionStream("deflate"); decode_positions is the same algorithm for tests.

#include <Eigen/Core>
#include <array>
#include <span>
#include <string>
#include <vector>

#include "stylefill/base/result.hpp"

namespace stylefill::report {

// Grid resolution: a display error of at most height / (2 * kStepsPerHeight).
inline constexpr double kStepsPerHeight = 2000.0;

struct EncodedPositions {
  int frames = 0;
  int joints = 0;
  std::array<double, 3> origin{};  // world position of grid point (0, 0, 0)
  double step = 0;                 // grid spacing in the clip's length unit (> 0)
  std::string data;                // base64(zlib(uint16 LE deltas))
};

// Encodes frame-major positions (frames * joints). `height` is the clip's skeleton
// height (motion::skeleton_height); a non-positive or non-finite height, or a
// non-finite position, is a validation error (nothing sensible to draw).
Result<EncodedPositions> encode_positions(std::span<const Eigen::Vector3d> positions, int frames, int joints,
                                          double height);

// The inverse, within step / 2 of the encoded positions. Errors on malformed data.
Result<std::vector<Eigen::Vector3d>> decode_positions(const EncodedPositions& encoded);

}  // namespace stylefill::report
