// The provenance a fill stores (enhance/provenance.hpp): ProvenanceWriter's text is the
// compact dump of provenance_document, byte for byte, with the database's `used`
// entries made once per database.
#include <doctest/doctest.h>

#include "stylefill/enhance/provenance.hpp"
#include "transfer_support.hpp"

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
    result.usage.pair_share = s;
    const std::string want = enhance::provenance_json_text(enhance::provenance_document(in));
    CHECK(writer.text(in, db) == want);
    CHECK(want.find("\"used\":[") != std::string::npos);
  }
  // A share of zero leaves the clip out, as the document does (pair 0 is squat's: its
  // styled clip's name, tab escaped, is in the text only while it has a share).
  CHECK(writer.text(in, db).find("squat\\ttab") != std::string::npos);
  result.usage.pair_share = shares[1];
  CHECK(writer.text(in, db).find("squat\\ttab") == std::string::npos);
  // Another database: its own entries (the names changed), not the first one's.
  clips[1].name = "renamed";
  auto rebuilt = StyleDb::build(clips, "neutral", "proud", st, plans);
  REQUIRE(rebuilt.ok());
  db = *rebuilt;
  in.db = db.get();
  in.target = &db->clips().front();
  result.usage.pair_share = shares[0];
  const std::string text = writer.text(in, db);
  CHECK(text == enhance::provenance_json_text(enhance::provenance_document(in)));
  CHECK(text.find("renamed") != std::string::npos);
  // The segmented method's segment starts sit inside wasGeneratedBy.
  st.method = Method::segmented;
  result.usage.segment_starts = {0, 40};
  CHECK(writer.text(in, db) == enhance::provenance_json_text(enhance::provenance_document(in)));
}
