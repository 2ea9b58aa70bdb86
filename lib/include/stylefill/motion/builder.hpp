#pragma once
// The bridge between the offline tier (bvh::BvhDocument) and the runtime tier
// (Skeleton, Animation). The only motion/ header that includes a bvh/ document.

#include "stylefill/bvh/document.hpp"
#include "stylefill/motion/animation.hpp"

namespace stylefill::motion {

// Validates the document and builds the skeleton and the channel-major animation.
Result<Animation> build_animation(const bvh::BvhDocument& doc);

// The skeleton alone as a document with no frames (for hashing and storage).
bvh::BvhDocument skeleton_document(const Skeleton& skeleton);

// The inverse of build_animation: a document that writes back to the same BVH.
bvh::BvhDocument to_document(const Animation& anim);

}  // namespace stylefill::motion
