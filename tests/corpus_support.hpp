#pragma once
// Test helpers of the corpus suites: a tiny animation built in code, its BVH text,
// one malformed BVH of each kind (made by mutating that text), and file writing.

#include <doctest/doctest.h>

#include <fstream>
#include <string>
#include <vector>

#include "stylefill/bvh/writer.hpp"
#include "stylefill/motion/builder.hpp"
#include "support.hpp"

namespace stylefill::test {

// Root "Hips" (6 channels) and "Leg" (3 rotations, End Site). Channel c of frame f is
// seed + c + 10 f, so frame 0 of seed 0 reads "0 1 2 3 4 5 6 7 8".
inline motion::Animation tiny_animation(int frames = 3, double seed = 0.0, double leg_length = 10.0) {
  using motion::Channel;
  std::vector<motion::JointDesc> joints(2);
  joints[0].name = "Hips";
  joints[0].channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition,
                        Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
  joints[1].name = "Leg";
  joints[1].parent = 0;
  joints[1].offset = {0, -leg_length, 0};
  joints[1].channels = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
  joints[1].end_site = Eigen::Vector3d(0, -leg_length, 0);
  auto sk = motion::Skeleton::create(joints, "tiny");
  REQUIRE(sk.ok());
  motion::Animation a;
  a.skeleton = *sk;
  a.frame_time = 0.05;
  a.frame_count = frames;
  a.values.resize(static_cast<std::size_t>(9) * frames);
  for (int c = 0; c < 9; ++c)
    for (int f = 0; f < frames; ++f) a.values[static_cast<std::size_t>(c) * frames + f] = seed + c + 10.0 * f;
  return a;
}

inline std::string tiny_bvh(int frames = 3, double seed = 0.0) {
  return bvh::write_bvh(motion::to_document(tiny_animation(frames, seed)));
}

inline std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  REQUIRE_MESSAGE(pos != std::string::npos, "'" << from << "' not in the text");
  return s.replace(pos, from.size(), to);
}

// One broken file of each kind; `kind` is a valid label naming it.
struct BadBvh {
  std::string kind;
  std::string text;
};

inline std::vector<BadBvh> malformed_bvhs() {
  const std::string t = tiny_bvh();
  return {
      {"truncated", t.substr(0, t.size() - 12)},
      {"non-numeric", replace_once(t, "\n0 1 2 ", "\n0 one 2 ")},
      {"value-count", replace_once(t, "\n0 1 2 3 4 5 6 7 8\n", "\n0 1 2 3 4 5 6 7\n")},
      {"absurd-frames", replace_once(t, "Frames: 3", "Frames: 999999999")},
      {"unknown-channel", replace_once(t, "Yrotation\n\t\tEnd Site", "Wrotation\n\t\tEnd Site")},
      {"unbalanced", replace_once(t, "}\nMOTION", "}\n}\nMOTION")},
      {"empty", ""},
      {"binary", std::string("HIERARCHY\nROOT \x01\x02\xff\x00\x7f", 16)},
      {"nan", replace_once(t, "\n0 1 2 ", "\n0 nan 2 ")},
      {"zero-frame-time", replace_once(t, "Frame Time: 0.05", "Frame Time: 0")},
      {"no-motion", t.substr(0, t.find("MOTION"))},
      {"joint-name", replace_once(t, "JOINT Leg", "JOINT Left Leg")},
  };
}

inline void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

}  // namespace stylefill::test
