#include "stylefill/bvh/writer.hpp"

#include <charconv>
#include <vector>

#include "stylefill/base/fs.hpp"

namespace stylefill::bvh {

namespace {

// Shortest decimal that reads back to the same double (std::to_chars round trip).
void append_number(std::string& out, double v) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ptr);
}

void indent(std::string& out, int depth) { out.append(static_cast<std::size_t>(depth), '\t'); }

void append_offset(std::string& out, const Vec3& v, int depth) {
  indent(out, depth);
  out += "OFFSET";
  for (double x : v) {
    out += ' ';
    append_number(out, x);
  }
  out += '\n';
}

}  // namespace

std::string write_hierarchy(const BvhDocument& doc) {
  std::string out = "HIERARCHY\n";
  const int n = static_cast<int>(doc.joints.size());
  // Depth of each joint from the parent array; joints are depth-first, so a block
  // closes whenever the next joint's parent is not the current one.
  std::vector<int> depth(n, 0);
  std::vector<int> open;  // stack of open joints
  auto close_block = [&](int closing) {
    const BvhJoint& c = doc.joints[closing];
    if (c.end_site) {
      indent(out, depth[closing] + 1);
      out += "End Site\n";
      indent(out, depth[closing] + 1);
      out += "{\n";
      append_offset(out, *c.end_site, depth[closing] + 2);
      indent(out, depth[closing] + 1);
      out += "}\n";
    }
    indent(out, depth[closing]);
    out += "}\n";
  };
  for (int i = 0; i < n; ++i) {
    const BvhJoint& j = doc.joints[i];
    while (!open.empty() && open.back() != j.parent) {
      const int closing = open.back();
      open.pop_back();
      close_block(closing);
    }
    depth[i] = j.parent < 0 ? 0 : depth[j.parent] + 1;
    indent(out, depth[i]);
    out += j.parent < 0 ? "ROOT " : "JOINT ";
    out += j.name;
    out += '\n';
    indent(out, depth[i]);
    out += "{\n";
    append_offset(out, j.offset, depth[i] + 1);
    indent(out, depth[i] + 1);
    out += "CHANNELS " + std::to_string(j.channels.size());
    for (Channel c : j.channels) {
      out += ' ';
      out += channel_name(c);
    }
    out += '\n';
    open.push_back(i);
  }
  while (!open.empty()) {
    const int closing = open.back();
    open.pop_back();
    close_block(closing);
  }
  return out;
}

std::string write_bvh(const BvhDocument& doc) {
  std::string out = write_hierarchy(doc);
  const int channels = doc.channel_count();
  out.reserve(out.size() + doc.frames.size() * 10 + 64);
  out += "MOTION\nFrames: " + std::to_string(doc.frame_count) + "\nFrame Time: ";
  append_number(out, doc.frame_time);
  out += '\n';
  for (int f = 0; f < doc.frame_count; ++f) {
    for (int c = 0; c < channels; ++c) {
      if (c) out += ' ';
      append_number(out, doc.frames[static_cast<std::size_t>(f) * channels + c]);
    }
    out += '\n';
  }
  return out;
}

Status write_bvh_file(const std::string& path, const BvhDocument& doc) {
  return write_file_atomic(path, write_bvh(doc));
}

}  // namespace stylefill::bvh
