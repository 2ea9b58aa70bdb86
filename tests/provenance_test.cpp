// The provenance a fill stores (enhance/provenance.hpp): ProvenanceWriter's text is the
// compact dump of provenance_document, byte for byte, with the database's `used`
// entries made once per database; `used` lists the largest shares by the stated rule,
// and `uses` sums up all of them and is read back strictly.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "stylefill/enhance/provenance.hpp"
#include "transfer_support.hpp"

namespace {
// TransferUsage::clip_share of these pair shares (each counts for both clips of its pair).
std::vector<double> of_pairs(const StyleDb& db, const std::vector<double>& pair_share) {
  transfer::TransferUsage u;
  u.clip_share.assign(db.clips().size(), 0.0);
  for (std::size_t p = 0; p < pair_share.size(); ++p) u.add_pair(db, static_cast<int>(p), pair_share[p]);
  return u.clip_share;
}
}  // namespace

TEST_CASE("provenance writer: the text of provenance_document byte for byte, each database's entries made once") {
  const Animation walk = action("walk"), squat = action("squat", 3.7);
  std::vector<LibraryClip> clips{lib(1, "walk", "neutral", walk), lib(2, "walk", "proud", styled(walk, "proud")),
                                 lib(3, "walk", "proud", styled(action("walk", 4.2), "proud")),
                                 lib(4, "squat", "neutral", squat), lib(5, "squat", "proud", styled(squat, "proud"))};
  clips[1].name = "walk \"quoted\" \\ back \xc3\xa9";  // escapes and UTF-8
  clips[4].name = "squat\ttab";
  TransferSettings st;
  spectral::FftPlans plans;
  auto built = StyleDb::build(clips, "neutral", "proud", st, plans);
  REQUIRE(built.ok());
  std::shared_ptr<const StyleDb> db = *built;
  REQUIRE(db->pairs().size() == 3);  // walk: 1 neutral x 2 styled; squat: 1 x 1
  transfer::ClipResult result;       // provenance reads its usage and metrics
  enhance::ProvenanceInput in;
  in.name = "walk_proud_g1";
  in.action = "walk";
  in.style = "proud";
  in.take = "g1";
  in.content_hash = "abc";
  in.frames = 120;
  in.fps = 30;
  in.target = &db->clips().front();
  in.result = &result;
  in.settings = &st;
  in.corpus_digest = "d1";
  in.captured_clips = 5;
  in.job_id = 7;
  in.created_at = "2026-12-23T04:00:00Z";
  enhance::ProvenanceWriter writer;
  const std::vector<std::vector<double>> shares{{0.5, 0.25, 0.25}, {0.0, 1.0, 0.0}, {0.7, 0.3 + 1e-16, 1e-300}};
  for (const auto& s : shares) {
    in.db = db.get();
    result.usage.clip_share = of_pairs(*db, s);
    const std::string want = enhance::provenance_json_text(enhance::provenance_document(in));
    CHECK(writer.text(in, db) == want);
    CHECK(want.find("\"used\":[") != std::string::npos);
  }
  // A share of zero leaves the clip out, as the document does (pair 0 is squat's: its
  // styled clip's name, tab escaped, is in the text only while it has a share).
  CHECK(writer.text(in, db).find("squat\\ttab") != std::string::npos);
  result.usage.clip_share = of_pairs(*db, shares[1]);
  CHECK(writer.text(in, db).find("squat\\ttab") == std::string::npos);
  // Another database: its own entries (the names changed), not the first one's.
  clips[1].name = "renamed";
  auto rebuilt = StyleDb::build(clips, "neutral", "proud", st, plans);
  REQUIRE(rebuilt.ok());
  db = *rebuilt;
  in.db = db.get();
  in.target = &db->clips().front();
  result.usage.clip_share = of_pairs(*db, shares[0]);
  const std::string text = writer.text(in, db);
  CHECK(text == enhance::provenance_json_text(enhance::provenance_document(in)));
  CHECK(text.find("renamed") != std::string::npos);
  // The segmented method's segment starts sit inside wasGeneratedBy.
  st.method = Method::segmented;
  result.usage.segment_starts = {0, 40};
  CHECK(writer.text(in, db) == enhance::provenance_json_text(enhance::provenance_document(in)));
}

TEST_CASE("provenance listing rule: the largest shares, at most kMaxListedUses, until 99.9% and below 1e-4") {
  using enhance::ClipUse;
  auto uniform = [](int n) {
    std::vector<ClipUse> u;
    for (int i = 0; i < n; ++i) u.push_back({i, i % 2 == 0, 2.0 / n});
    return u;
  };
  CHECK(enhance::listed_uses(uniform(22)).size() == 22);  // Bandai-1's databases: every clip
  const auto many = uniform(100);
  CHECK(enhance::listed_uses(many).size() == enhance::kMaxListedUses);
  // One clip with nearly all the weight, and a tail of tiny shares: the one clip, and
  // the tail's only entry at 1e-4 (the threshold is inclusive).
  std::vector<ClipUse> skewed{{0, true, 0.9995}, {1, false, 1e-4}, {2, true, 1e-5}, {3, false, 1e-5}};
  for (int i = 4; i < 40; ++i) skewed.push_back({i, true, 1e-6});
  CHECK(enhance::listed_uses(skewed) == std::vector<std::size_t>{0, 1});
  // The bound, on shares of every size: listed in database order; nothing unlisted
  // outweighs a listed share; and either the cap is reached or the listed hold 99.9%
  // of the total and every unlisted share is below 1e-4.
  std::vector<ClipUse> mixed;
  for (int i = 0; i < 60; ++i) mixed.push_back({i, i % 3 == 0, std::exp(-0.5 * ((i * 37) % 60))});
  for (const std::vector<ClipUse>* uses : std::initializer_list<const std::vector<ClipUse>*>{&many, &skewed, &mixed}) {
    const std::vector<std::size_t> listed = enhance::listed_uses(*uses);
    CHECK(std::is_sorted(listed.begin(), listed.end()));
    double total = 0, in_list = 0, smallest_listed = 2, largest_unlisted = 0;
    std::vector<char> is_listed(uses->size(), 0);
    for (std::size_t i : listed) {
      is_listed[i] = 1;
      in_list += (*uses)[i].share;
      smallest_listed = std::min(smallest_listed, (*uses)[i].share);
    }
    for (std::size_t i = 0; i < uses->size(); ++i) {
      total += (*uses)[i].share;
      if (!is_listed[i]) largest_unlisted = std::max(largest_unlisted, (*uses)[i].share);
    }
    CHECK(largest_unlisted <= smallest_listed);
    if (listed.size() < enhance::kMaxListedUses) {
      CHECK(in_list >= enhance::kListedMass * total);
      CHECK(largest_unlisted < enhance::kMinListedShare);
    }
  }
}

TEST_CASE("provenance of a large database: used lists the largest shares, uses sums up all of them, and damage is refused") {
  // 20 neutral and 20 styled takes of walk: 400 pairs, 40 clips with a share.
  std::vector<LibraryClip> clips;
  for (int t = 1; t <= 20; ++t) {
    const Animation n = action("walk", 3.0 + 0.05 * t, 30, t), s = styled(action("walk", 3.1 + 0.05 * t, 30, t), "proud");
    clips.push_back(lib(2 * t - 1, "walk", "neutral", n));
    clips.push_back(lib(2 * t, "walk", "proud", s));
    clips[clips.size() - 2].take = clips.back().take = std::to_string(100 + t);
  }
  TransferSettings st;
  spectral::FftPlans plans;
  auto built = StyleDb::build(clips, "neutral", "proud", st, plans);
  REQUIRE(built.ok());
  std::shared_ptr<const StyleDb> db = *built;
  REQUIRE(db->pairs().size() == 400);
  transfer::ClipResult result;
  // Shares falling with the pair index, summing to 1.
  double sum = 0;
  for (std::size_t k = 0; k < 400; ++k) sum += std::exp(-0.01 * k);
  std::vector<double> pair_share;
  for (std::size_t k = 0; k < 400; ++k) pair_share.push_back(std::exp(-0.01 * k) / sum);
  result.usage.clip_share = of_pairs(*db, pair_share);
  enhance::ProvenanceInput in;
  in.name = "walk_proud_g1";
  in.action = in.style = "x";
  in.content_hash = "abc";
  in.target = &db->clips().front();
  in.db = db.get();
  in.result = &result;
  in.settings = &st;
  in.corpus_digest = "d1";
  in.captured_clips = 40;
  const nlohmann::json doc = enhance::provenance_document(in);
  enhance::ProvenanceWriter writer;
  CHECK(writer.text(in, db) == enhance::provenance_json_text(doc));
  CHECK(doc["schema_version"] == enhance::kProvenanceVersion);
  CHECK(doc["used"].size() == enhance::kMaxListedUses);
  CHECK(doc["uses"]["count"] == 40);
  CHECK(doc["uses"]["listed"] == enhance::kMaxListedUses);
  const std::vector<enhance::ClipUse> uses = enhance::clip_uses(*db, result);
  REQUIRE(uses.size() == 40);
  CHECK(doc["uses"]["digest"] == enhance::uses_digest(*db, uses));
  double listed_share = 0;
  for (const auto& u : doc["used"]) listed_share += u["share"].get<double>();
  CHECK(doc["uses"]["listed_share"].get<double>() == doctest::Approx(listed_share / 2).epsilon(1e-12));
  REQUIRE(doc["uses"]["by_action"].size() == 2);  // walk as the reference, walk as the source
  for (const auto& g : doc["uses"]["by_action"]) {
    CHECK(g["clips"] == 20);
    CHECK(g["share"].get<double>() == doctest::Approx(1.0).epsilon(1e-12));
  }
  CHECK(doc["uses"]["by_action"][0]["style"] == "neutral");
  CHECK(doc["uses"]["by_action"][1]["style"] == "proud");
  // The size does not grow with the database: 40 clips or 4,000, 32 entries.
  CHECK(enhance::provenance_json_text(doc).size() < 16 * 1024);

  auto links = enhance::read_provenance_links(doc, "test");
  REQUIRE_MESSAGE(links.ok(), links.error().to_string());
  CHECK_FALSE(links->complete());
  CHECK(links->count == 40);
  CHECK(links->groups.size() == 2);
  // Damaged summaries, each refused with its JSON pointer.
  const std::vector<std::pair<std::string, std::function<void(nlohmann::json&)>>> damage{
      {"/uses/count", [](nlohmann::json& d) { d["uses"]["count"] = "forty"; }},
      {"/uses/count", [](nlohmann::json& d) { d["uses"]["count"] = 10; }},
      {"/uses/listed", [](nlohmann::json& d) { d["uses"]["listed"] = 31; }},
      {"/uses/listed", [](nlohmann::json& d) { d["used"].erase(0); }},
      {"/uses/digest", [](nlohmann::json& d) { d["uses"]["digest"] = "not-hex"; }},
      {"/uses/by_action", [](nlohmann::json& d) { d["uses"]["by_action"][0]["clips"] = 19; }},
      {"/uses/by_action/1/role", [](nlohmann::json& d) { d["uses"]["by_action"][1].erase("role"); }},
      {"/uses", [](nlohmann::json& d) { d.erase("uses"); }},
      {"/uses/listed_share", [](nlohmann::json& d) { d["uses"]["listed_share"] = "most"; }},
      {"/uses/by_action/0/share", [](nlohmann::json& d) { d["uses"]["by_action"][0]["share"] = -0.5; }},
      {"/uses/by_action/0/role", [](nlohmann::json& d) { d["uses"]["by_action"][0]["role"] = "source"; }},
      {"/uses/by_action/1", [](nlohmann::json& d) { d["uses"]["by_action"][1]["role"] = "reference_neutral"; }},
      {"/uses/by_action/0/clips", [](nlohmann::json& d) { d["uses"]["by_action"][0]["clips"] = std::int64_t{1} << 31; }},
  };
  for (const auto& [pointer, change] : damage) {
    CAPTURE(pointer);
    nlohmann::json d = doc;
    change(d);
    const auto bad = enhance::read_provenance_links(d, "test");
    REQUIRE_FALSE(bad.ok());
    CHECK(bad.error().message.find("provenance " + pointer + ":") != std::string::npos);
  }
}
