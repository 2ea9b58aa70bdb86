#include "stylefill/bvh/document.hpp"

#include "stylefill/base/label.hpp"

#include <array>
#include <cmath>
#include <unordered_set>

namespace stylefill::bvh {

namespace {
constexpr std::array<std::string_view, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                           "Xrotation", "Yrotation", "Zrotation"};
}

std::string_view channel_name(Channel c) { return kChannelNames[static_cast<int>(c)]; }

std::optional<Channel> parse_channel(std::string_view s) {
  for (int i = 0; i < 6; ++i)
    if (kChannelNames[i] == s) return static_cast<Channel>(i);
  return std::nullopt;
}

int BvhDocument::channel_count() const {
  int n = 0;
  for (const auto& j : joints) n += static_cast<int>(j.channels.size());
  return n;
}

// Why `name` would not come back byte for byte from our writer and reader, or a
// whitespace-splitting reader's (Blender, three.js), or "" when it would.
std::string joint_name_problem(std::string_view name) {
  if (name.empty()) return "is empty";
  if (name.size() > 128) return "is longer than 128 characters";
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u >= 0x7f)
      return u == ' ' || (u >= '\t' && u <= '\r') ? "contains whitespace" : "contains a byte outside printable ASCII";
    if (c == '{') return "contains '{'";
  }
  return "";
}

std::string joint_name_message(std::string_view name, const std::string& why) {
  return "joint name '" + printable(name) + "' " + why +
         "; a joint name is one word of printable ASCII (no whitespace, no '{'), at most 128 characters; rename "
         "the joint, e.g. with '_'";
}

Status BvhDocument::validate() const {
  auto fail = [&](const std::string& msg, int line = 0) {
    return Status(make_error(ErrorCode::validation, msg, source, line));
  };
  if (joints.empty()) return fail("no joints");
  if (joints[0].parent != -1) return fail("the first joint must be the root", joints[0].line);
  std::unordered_set<std::string> names;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const BvhJoint& j = joints[i];
    if (i > 0 && (j.parent < 0 || j.parent >= static_cast<int>(i)))
      return fail("joint '" + j.name + "' must have a parent declared before it", j.line);
    if (j.name.empty()) return fail("joint without a name", j.line);
    if (!names.insert(j.name).second) return fail("duplicate joint name '" + j.name + "'", j.line);
    if (j.channels.size() > 6) return fail("joint '" + j.name + "' has more than 6 channels", j.line);
    std::array<int, 6> seen{};
    for (Channel c : j.channels)
      if (++seen[static_cast<int>(c)] > 1)
        return fail("joint '" + j.name + "' lists channel " + std::string(channel_name(c)) + " twice",
                    j.line);
    for (double v : j.offset)
      if (!std::isfinite(v)) return fail("joint '" + j.name + "' has a non-finite offset", j.line);
    if (j.end_site)
      for (double v : *j.end_site)
        if (!std::isfinite(v)) return fail("joint '" + j.name + "' has a non-finite End Site", j.line);
  }
  if (!(frame_time > 0.0) || !std::isfinite(frame_time))
    return fail("Frame Time must be a positive number of seconds");
  if (frame_count < 1) return fail("the clip has no frames");
  const std::size_t expect = static_cast<std::size_t>(frame_count) * channel_count();
  if (frames.size() != expect)
    return fail("frame data holds " + std::to_string(frames.size()) + " values, expected " +
                std::to_string(expect));
  for (std::size_t k = 0; k < frames.size(); ++k)
    if (!std::isfinite(frames[k]))
      return fail("non-finite value in frame " + std::to_string(k / channel_count()));
  return {};
}

}  // namespace stylefill::bvh
