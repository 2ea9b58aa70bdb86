#pragma once
// Procedural clips, libraries and a stylize engine for the transfer tests
// (transfer, segments, windowed, analysis reuse and provenance tests): every clip
// decomposed around one rotation reference,
// as enhance does.

#include <doctest/doctest.h>

#include <memory>
#include <string>
#include <vector>

#include "stylefill/motion/procedural.hpp"
#include "stylefill/transfer/stylize.hpp"

namespace {

using namespace stylefill;
using namespace stylefill::motion;
using namespace stylefill::transfer;

// Every clip of a test is decomposed around one rotation reference, as enhance does.
const RotationReferencePtr& shared_reference() {
  static const RotationReferencePtr ref = [] {
    auto w = procedural_action("walk", 4.0, 30.0, 1);
    const Animation* clips[] = {&w.value()};
    return rotation_reference(clips);
  }();
  return ref;
}

std::shared_ptr<const Motion> motion_of(const Animation& a) {
  auto m = decompose(a, {}, shared_reference());
  if (!m.ok()) FAIL(m.error().to_string());
  return std::make_shared<const Motion>(std::move(m).value());
}

Animation action(const std::string& name, double seconds = 4.0, double fps = 30.0, int take = 1) {
  auto a = procedural_action(name, seconds, fps, take);
  REQUIRE(a.ok());
  return std::move(a).value();
}

Animation styled(const Animation& a, const std::string& style) {
  auto s = procedural_style(style);
  REQUIRE(s.ok());
  auto r = apply_style(a, *s);
  REQUIRE(r.ok());
  return std::move(r).value();
}

LibraryClip lib(std::int64_t id, const std::string& action, const std::string& style, const Animation& a) {
  return {id, action + "_" + style, action, style, "h" + std::to_string(id), motion_of(a)};
}

struct Engine {
  spectral::FftPlans plans;
  std::shared_ptr<const StyleDb> db;
  std::unique_ptr<Workspace> ws;
  TransferSettings st;
  Engine(std::vector<LibraryClip> clips, const std::string& style, TransferSettings settings) : st(settings) {
    auto r = StyleDb::build(std::move(clips), "neutral", style, st, plans);
    if (!r.ok()) FAIL(r.error().to_string());
    db = *r;
    ws = std::make_unique<Workspace>(*db, plans, st);
  }
  Motion run(const Motion& target) {
    plans.prepare(target.frame_count);
    ws = std::make_unique<Workspace>(*db, plans, st);  // scratch sized for the new plan
    return stylize(target, *db, st, plans, *ws).value().motion;
  }
};

}  // namespace
