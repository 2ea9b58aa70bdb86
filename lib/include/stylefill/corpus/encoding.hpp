#pragma once
// The canonical byte forms of a clip, shared by storage and hashing, usable without
// a database (the runner and tests hash clips they hold in memory).
//
// Frames blob: little-endian IEEE-754 binary64, row-major [frame][channel], channels
// in the skeleton's depth-first order (the order of a BVH MOTION line); 8 * frames *
// channels bytes. Written byte by byte, so the layout is the same on any host.
//
// Content hash: SHA-256 (hex) of
//   "stylefill-clip-v1\n" + skeleton hash + "\n" + frame_time as the shortest decimal
//   that reads back exactly (std::to_chars) + "\n" + frame_count + "\n" +
//   channel_count + "\n" + frames blob.
// Labels are not hashed: equal content is the same clip whatever it is called.

#include <span>
#include <string>
#include <vector>

#include "stylefill/base/result.hpp"
#include "stylefill/motion/animation.hpp"

namespace stylefill::corpus {

// The skeleton as canonical HIERARCHY text (bvh::write_hierarchy of
// motion::skeleton_document): what the skeletons table stores.
std::string skeleton_text(const motion::Skeleton& skeleton);
// SHA-256 (hex) of skeleton_text().
std::string skeleton_hash(const motion::Skeleton& skeleton);

// The frames blob of a channel-major animation.
std::vector<unsigned char> encode_frames(const motion::Animation& anim);
// Fills `anim.values` (channel-major) from a blob; fails unless the blob holds exactly
// frame_count * channel_count values. `source` names the clip in errors.
Status decode_frames(std::span<const unsigned char> blob, int frame_count, int channel_count,
                     std::vector<double>& values, const std::string& source);

// The content hash from its parts (see above), without re-encoding.
std::string content_hash(std::string_view skeleton_hash, double frame_time, int frame_count, int channel_count,
                         std::span<const unsigned char> frames_blob);
// The content hash of an animation.
std::string content_hash(const motion::Animation& anim);

}  // namespace stylefill::corpus
