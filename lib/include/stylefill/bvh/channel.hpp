#pragma once
// BVH channel kinds. Shared by the parser tier (bvh/) and the runtime tier (motion/),
// which includes only this header of bvh/.

#include <cstdint>
#include <optional>
#include <string_view>

namespace stylefill::bvh {

// One BVH channel. Positions are in the file's length unit, rotations in degrees.
enum class Channel : std::uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

// The channel's BVH keyword, e.g. "Zrotation".
std::string_view channel_name(Channel c);
// Parses a BVH channel keyword (exact, case-sensitive as in the format); nullopt if unknown.
std::optional<Channel> parse_channel(std::string_view s);
inline bool is_rotation(Channel c) { return c >= Channel::Xrotation; }
// Axis 0/1/2 for X/Y/Z of either kind.
inline int channel_axis(Channel c) { return static_cast<int>(c) % 3; }

}  // namespace stylefill::bvh
