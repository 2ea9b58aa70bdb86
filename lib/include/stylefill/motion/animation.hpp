#pragma once
// A clip in channel space: the raw BVH channel values of every frame, stored
// channel-major [channel][frame] so a channel is one contiguous signal.

#include <span>
#include <vector>

#include "stylefill/motion/skeleton.hpp"

namespace stylefill::motion {

struct Animation {
  SkeletonPtr skeleton;
  double frame_time = 0.0;       // seconds per frame
  int frame_count = 0;
  std::vector<double> values;    // [channel][frame], channel_count * frame_count

  double fps() const { return 1.0 / frame_time; }
  std::span<const double> channel(int c) const {
    return {values.data() + static_cast<std::size_t>(c) * frame_count, static_cast<std::size_t>(frame_count)};
  }
  std::span<double> channel(int c) {
    return {values.data() + static_cast<std::size_t>(c) * frame_count, static_cast<std::size_t>(frame_count)};
  }
  double at(int c, int f) const { return values[static_cast<std::size_t>(c) * frame_count + f]; }
};

}  // namespace stylefill::motion
