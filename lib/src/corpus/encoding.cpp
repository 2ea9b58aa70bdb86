#include "stylefill/corpus/encoding.hpp"

#include <bit>
#include <charconv>
#include <cstdint>
#include <limits>

#include "stylefill/base/sha256.hpp"
#include "stylefill/bvh/writer.hpp"
#include "stylefill/motion/builder.hpp"

namespace stylefill::corpus {

static_assert(sizeof(double) == 8 && std::numeric_limits<double>::is_iec559, "binary64 doubles required");

namespace {
void store_le(unsigned char* p, double v) {
  const auto u = std::bit_cast<std::uint64_t>(v);
  for (int i = 0; i < 8; ++i) p[i] = static_cast<unsigned char>(u >> (8 * i));
}
double load_le(const unsigned char* p) {
  std::uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return std::bit_cast<double>(u);
}
}  // namespace

std::string skeleton_text(const motion::Skeleton& skeleton) {
  return bvh::write_hierarchy(motion::skeleton_document(skeleton));
}

std::string skeleton_hash(const motion::Skeleton& skeleton) { return sha256_hex(skeleton_text(skeleton)); }

std::vector<unsigned char> encode_frames(const motion::Animation& anim) {
  const int channels = anim.skeleton->channel_count();
  std::vector<unsigned char> out(static_cast<std::size_t>(anim.frame_count) * channels * 8);
  unsigned char* p = out.data();
  for (int f = 0; f < anim.frame_count; ++f)
    for (int c = 0; c < channels; ++c, p += 8) store_le(p, anim.at(c, f));
  return out;
}

Status decode_frames(std::span<const unsigned char> blob, int frame_count, int channel_count,
                     std::vector<double>& values, const std::string& source) {
  if (frame_count < 0 || channel_count < 0)
    return make_error(ErrorCode::database, "negative frame or channel count", source);
  const std::size_t n = static_cast<std::size_t>(frame_count) * static_cast<std::size_t>(channel_count);
  if (blob.size() != n * 8)
    return make_error(ErrorCode::database,
                      "frames blob has " + std::to_string(blob.size()) + " bytes, expected " +
                          std::to_string(n * 8) + " (" + std::to_string(frame_count) + " frames x " +
                          std::to_string(channel_count) + " channels x 8)",
                      source);
  values.resize(n);
  const unsigned char* p = blob.data();
  for (int f = 0; f < frame_count; ++f)
    for (int c = 0; c < channel_count; ++c, p += 8)
      values[static_cast<std::size_t>(c) * frame_count + f] = load_le(p);
  return {};
}

std::string content_hash(std::string_view skeleton_hash, double frame_time, int frame_count, int channel_count,
                         std::span<const unsigned char> frames_blob) {
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, frame_time).ptr;
  std::string head = "stylefill-clip-v1\n";
  head += skeleton_hash;
  head += '\n';
  head.append(buf, end);
  head += '\n' + std::to_string(frame_count) + '\n' + std::to_string(channel_count) + '\n';
  Sha256 h;
  h.update(head);
  h.update(frames_blob);
  return h.hex();
}

std::string content_hash(const motion::Animation& anim) {
  return content_hash(skeleton_hash(*anim.skeleton), anim.frame_time, anim.frame_count,
                      anim.skeleton->channel_count(), encode_frames(anim));
}

}  // namespace stylefill::corpus
