#pragma once
// BVH writer. Numbers are printed in their shortest form that reads back to the
// same double, so read -> write -> read is bit-exact. Output uses tabs and LF.

#include <string>

#include "stylefill/bvh/document.hpp"

namespace stylefill::bvh {

// The HIERARCHY section only. Also the canonical skeleton text that is hashed.
std::string write_hierarchy(const BvhDocument& doc);

// The whole file (HIERARCHY and MOTION).
std::string write_bvh(const BvhDocument& doc);

// Writes atomically: a temporary file beside `path`, fsync, then rename.
Status write_bvh_file(const std::string& path, const BvhDocument& doc);

}  // namespace stylefill::bvh
