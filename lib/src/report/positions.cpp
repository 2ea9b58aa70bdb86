#include "stylefill/report/positions.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "stylefill/base/base64.hpp"

namespace stylefill::report {

namespace {
constexpr double kMaxLevel = 65535.0;
}

Result<EncodedPositions> encode_positions(std::span<const Eigen::Vector3d> positions, int frames, int joints,
                                          double height) {
  if (frames < 0 || joints < 0 || positions.size() != static_cast<std::size_t>(frames) * joints)
    return make_error(ErrorCode::internal, "positions do not hold frames * joints entries");
  if (!(height > 0) || !std::isfinite(height))
    return make_error(ErrorCode::validation, "the skeleton has no positive finite height to scale the display");
  EncodedPositions out;
  out.frames = frames;
  out.joints = joints;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& p : positions) {
    if (!p.allFinite()) return make_error(ErrorCode::validation, "a joint position is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (positions.empty()) lo = hi = Eigen::Vector3d::Zero();
  const double extent = (hi - lo).maxCoeff();
  out.step = std::max(height / kStepsPerHeight, extent / kMaxLevel);
  for (int a = 0; a < 3; ++a) out.origin[a] = lo[a];

  std::string raw(positions.size() * 6, '\0');
  std::array<std::uint16_t, 3> prev{};
  const std::size_t per_frame = static_cast<std::size_t>(joints);
  for (int j = 0; j < joints; ++j) {
    for (int f = 0; f < frames; ++f) {
      const auto& p = positions[static_cast<std::size_t>(f) * per_frame + j];
      for (int a = 0; a < 3; ++a) {
        const double level = std::clamp(std::round((p[a] - lo[a]) / out.step), 0.0, kMaxLevel);
        const auto q = static_cast<std::uint16_t>(level);
        // Delta against the same joint's previous frame (frame 0: against 0).
        if (f == 0) prev[a] = 0;
        const auto d = static_cast<std::uint16_t>(q - prev[a]);
        prev[a] = q;
        const std::size_t at = ((static_cast<std::size_t>(f) * per_frame + j) * 3 + a) * 2;
        raw[at] = static_cast<char>(d & 0xff);
        raw[at + 1] = static_cast<char>(d >> 8);
      }
    }
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), Z_BEST_COMPRESSION) != Z_OK)
    return make_error(ErrorCode::internal, "zlib compression failed");
  packed.resize(packed_size);
  out.data = base64_encode(packed);
  return out;
}

Result<std::vector<Eigen::Vector3d>> decode_positions(const EncodedPositions& e) {
  if (e.frames < 0 || e.joints < 0 || !(e.step > 0))
    return make_error(ErrorCode::parse, "encoded positions have a bad shape or step");
  auto packed = base64_decode(e.data);
  if (!packed.ok()) return packed.take_error();
  const std::size_t count = static_cast<std::size_t>(e.frames) * e.joints;
  std::string raw(count * 6, '\0');
  uLongf raw_size = static_cast<uLongf>(raw.size());
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_size, reinterpret_cast<const Bytef*>(packed->data()),
                 static_cast<uLong>(packed->size())) != Z_OK ||
      raw_size != raw.size())
    return make_error(ErrorCode::parse, "encoded positions do not inflate to frames * joints * 6 bytes");
  std::vector<Eigen::Vector3d> out(count);
  std::vector<std::uint16_t> level(static_cast<std::size_t>(e.joints) * 3, 0);
  for (std::size_t i = 0; i < count; ++i) {
    for (int a = 0; a < 3; ++a) {
      const std::size_t at = (i * 3 + a) * 2;
      const auto d = static_cast<std::uint16_t>(static_cast<unsigned char>(raw[at]) |
                                                (static_cast<unsigned char>(raw[at + 1]) << 8));
      auto& q = level[(i % e.joints) * 3 + a];
      q = static_cast<std::uint16_t>(q + d);
      out[i][a] = e.origin[a] + e.step * q;
    }
  }
  return out;
}

}  // namespace stylefill::report
