#include "stylefill/bvh/portable.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <unordered_map>

#include "stylefill/base/label.hpp"

namespace stylefill::bvh {

namespace {

bool has_position(const BvhJoint& j) {
  return std::any_of(j.channels.begin(), j.channels.end(), [](Channel c) { return !is_rotation(c); });
}

// The value of channel `c` (global index) at every frame is within tolerance of frame 0's.
bool constant_channel(const BvhDocument& doc, int c, int channels) {
  const double v0 = doc.frames[static_cast<std::size_t>(c)];
  const double tol = 1e-10 * std::max(1.0, std::fabs(v0));
  for (int f = 1; f < doc.frame_count; ++f)
    if (std::fabs(doc.frames[static_cast<std::size_t>(f) * channels + c] - v0) > tol) return false;
  return true;
}

}  // namespace

BvhDocument make_portable(const BvhDocument& doc, PortableReport* report) {
  assert(doc.validate().ok());
  const int in_channels = doc.channel_count();
  BvhDocument out;
  out.source = doc.source;
  out.frame_time = doc.frame_time;
  out.frame_count = doc.frame_count;
  out.joints = doc.joints;
  PortableReport rep;
  // For every output channel, where its values come from: an input channel, or a
  // constant (an added axis).
  struct Source {
    int channel = -1;  // input channel, or -1 for `value`
    double value = 0;
  };
  std::vector<Source> sources;
  sources.reserve(static_cast<std::size_t>(in_channels) + 3);
  int begin = 0;
  for (std::size_t i = 0; i < doc.joints.size(); ++i) {
    const BvhJoint& j = doc.joints[i];
    BvhJoint& o = out.joints[i];
    const int n = static_cast<int>(j.channels.size());
    if (!has_position(j)) {
      for (int k = 0; k < n; ++k) sources.push_back({begin + k, 0});
      begin += n;
      continue;
    }
    bool moving = j.parent < 0;
    for (int k = 0; k < n && !moving; ++k)
      if (!is_rotation(j.channels[k]) && !constant_channel(doc, begin + k, in_channels)) moving = true;
    o.channels.clear();
    if (moving) {
      // All three axes as channels, in the file's order, missing ones first.
      std::array<bool, 3> present{};
      for (Channel c : j.channels)
        if (!is_rotation(c)) present[channel_axis(c)] = true;
      for (int a = 0; a < 3; ++a)
        if (!present[a]) {
          o.channels.push_back(static_cast<Channel>(a));
          sources.push_back({-1, j.offset[a]});
        }
      for (int k = 0; k < n; ++k) {
        o.channels.push_back(j.channels[k]);
        sources.push_back({begin + k, 0});
      }
      o.offset = {0, 0, 0};
      ++rep.zeroed;
    } else {
      for (int k = 0; k < n; ++k) {
        if (is_rotation(j.channels[k])) {
          o.channels.push_back(j.channels[k]);
          sources.push_back({begin + k, 0});
        } else {
          o.offset[channel_axis(j.channels[k])] = doc.frames[static_cast<std::size_t>(begin + k)];
        }
      }
      ++rep.folded;
    }
    begin += n;
  }
  const int out_channels = static_cast<int>(sources.size());
  out.frames.resize(static_cast<std::size_t>(out.frame_count) * out_channels);
  for (int f = 0; f < out.frame_count; ++f) {
    const double* in = doc.frames.data() + static_cast<std::size_t>(f) * in_channels;
    double* row = out.frames.data() + static_cast<std::size_t>(f) * out_channels;
    for (int c = 0; c < out_channels; ++c) row[c] = sources[c].channel >= 0 ? in[sources[c].channel] : sources[c].value;
  }
  if (report) *report = rep;
  return out;
}

bool is_portable(const BvhDocument& doc) {
  for (const BvhJoint& j : doc.joints) {
    if (!has_position(j)) continue;
    std::array<bool, 3> present{};
    for (Channel c : j.channels)
      if (!is_rotation(c)) present[channel_axis(c)] = true;
    if (!(present[0] && present[1] && present[2])) return false;
    if (j.offset[0] != 0 || j.offset[1] != 0 || j.offset[2] != 0) return false;
  }
  return true;
}

bool is_binding_syntax(char c) { return std::string_view(":./[]\\").find(c) != std::string_view::npos; }

std::string portable_joint_name(std::string_view name) {
  std::string out(name);
  std::replace_if(out.begin(), out.end(), is_binding_syntax, '_');
  return out;
}

Result<std::vector<JointRename>> portable_joint_names(const BvhDocument& doc) {
  std::vector<JointRename> renamed;
  std::unordered_map<std::string, const std::string*> owner;  // portable name -> stored name
  for (const BvhJoint& j : doc.joints) {
    // A name import would refuse (a corpus imported under another rule) has no portable form.
    if (const std::string why = joint_name_problem(j.name); !why.empty())
      return make_error(ErrorCode::validation, joint_name_message(j.name, why), doc.source, j.line);
    std::string p = portable_joint_name(j.name);
    const auto [at, fresh] = owner.emplace(p, &j.name);
    if (!fresh)
      return make_error(ErrorCode::validation,
                        "joints '" + printable(*at->second, 128) + "' and '" + printable(j.name, 128) +
                            "' would both be named '" + printable(p, 128) +
                            "' in the portable form (which writes each of ': . / [ ] \\' as '_'); rename one of them",
                        doc.source, j.line);
    if (p != j.name) renamed.push_back({j.name, std::move(p)});
  }
  return renamed;
}

Result<PortableClip> portable_clip(const BvhDocument& doc, PortableReport* report) {
  SF_ASSIGN(std::vector<JointRename> renamed, portable_joint_names(doc));
  PortableClip out{make_portable(doc, report), std::move(renamed)};
  for (BvhJoint& j : out.doc.joints) j.name = portable_joint_name(j.name);
  return out;
}

}  // namespace stylefill::bvh
