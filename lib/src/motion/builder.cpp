#include "stylefill/motion/builder.hpp"

namespace stylefill::motion {

namespace {
Eigen::Vector3d to_eigen(const bvh::Vec3& v) { return {v[0], v[1], v[2]}; }
bvh::Vec3 to_array(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

Result<Animation> build_animation(const bvh::BvhDocument& doc) {
  SF_TRY(doc.validate());
  std::vector<JointDesc> joints;
  joints.reserve(doc.joints.size());
  for (const bvh::BvhJoint& j : doc.joints) {
    JointDesc d;
    d.name = j.name;
    d.parent = j.parent;
    d.offset = to_eigen(j.offset);
    d.channels = j.channels;
    if (j.end_site) d.end_site = to_eigen(*j.end_site);
    joints.push_back(std::move(d));
  }
  SF_ASSIGN(SkeletonPtr skeleton, Skeleton::create(std::move(joints), doc.source));
  Animation anim;
  anim.skeleton = skeleton;
  anim.frame_time = doc.frame_time;
  anim.frame_count = doc.frame_count;
  const int channels = skeleton->channel_count();
  anim.values.resize(static_cast<std::size_t>(channels) * doc.frame_count);
  for (int f = 0; f < doc.frame_count; ++f)
    for (int c = 0; c < channels; ++c)
      anim.values[static_cast<std::size_t>(c) * doc.frame_count + f] =
          doc.frames[static_cast<std::size_t>(f) * channels + c];
  return anim;
}

bvh::BvhDocument skeleton_document(const Skeleton& skeleton) {
  bvh::BvhDocument doc;
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const JointDesc& d = skeleton.joint(j);
    bvh::BvhJoint b;
    b.name = d.name;
    b.parent = d.parent;
    b.offset = to_array(d.offset);
    b.channels = d.channels;
    if (d.end_site) b.end_site = to_array(*d.end_site);
    doc.joints.push_back(std::move(b));
  }
  return doc;
}

bvh::BvhDocument to_document(const Animation& anim) {
  bvh::BvhDocument doc = skeleton_document(*anim.skeleton);
  doc.frame_time = anim.frame_time;
  doc.frame_count = anim.frame_count;
  const int channels = anim.skeleton->channel_count();
  doc.frames.resize(static_cast<std::size_t>(channels) * anim.frame_count);
  for (int f = 0; f < anim.frame_count; ++f)
    for (int c = 0; c < channels; ++c)
      doc.frames[static_cast<std::size_t>(f) * channels + c] = anim.at(c, f);
  return doc;
}

}  // namespace stylefill::motion
