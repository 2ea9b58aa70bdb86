// Labels, name templates and the labels CSV: the text rules that decide what an
// imported clip is called (and so which folders export writes).
#include <doctest/doctest.h>

#include <fstream>
#include <string>

#include "stylefill/base/csv.hpp"
#include "stylefill/base/label.hpp"
#include "stylefill/base/name_template.hpp"
#include "stylefill/corpus/labels.hpp"
#include "support.hpp"

using namespace stylefill;
using namespace stylefill::corpus;

namespace {
// The match as "name=value;..." for compact comparisons; "none" when it fails.
std::string split(const std::string& tmpl, const std::string& name) {
  auto t = NameTemplate::parse(tmpl);
  REQUIRE_MESSAGE(t.ok(), t.error().to_string());
  const auto m = t->match(name);
  if (!m) return "none";
  std::string out;
  for (const auto& [k, v] : *m) out += (k.empty() ? "*" : k) + "=" + v + ";";
  return out;
}

const std::string kBandai = "dataset-1_{action}_{style}_{take}.bvh";
}  // namespace

TEST_CASE("corpus labels: valid labels are lower-cased, invalid ones name the file and the rule") {
  CHECK(*normalize_label("walk", "action", "a.bvh") == "walk");
  CHECK(*normalize_label("Not-Confident", "style", "a.bvh") == "not-confident");
  CHECK(*normalize_label("0_a-b", "take", "a.bvh") == "0_a-b");
  CHECK(*normalize_label(std::string(64, 'x'), "take", "a.bvh") == std::string(64, 'x'));
  const auto bad = normalize_label("Kick!", "action", "foo.bvh");
  REQUIRE(!bad.ok());
  CHECK(bad.error().to_string() == "foo.bvh: action label 'Kick!': labels may only contain a-z, 0-9, '_' and '-'");
  CHECK(bad.error().code == ErrorCode::validation);
  struct Case {
    std::string label;
    const char* says;
  };
  const Case cases[] = {
      {"../x", "may only contain"},  {"a b", "may only contain"},   {"a/b", "may only contain"},
      {"\"q\"", "may only contain"}, {"'q'", "may only contain"},   {"", "must not be empty"},
      {"-x", "must start with"},     {"_x", "must start with"},     {".", "may only contain"},
      {"caf\xc3\xa9", "may only contain"}, {std::string(65, 'a'), "longer than 64"}, {std::string("a\0b", 3), "may only contain"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.label);
    const auto r = normalize_label(c.label, "style", "dir/x.bvh", 7);
    REQUIRE(!r.ok());
    CHECK(r.error().file == "dir/x.bvh");
    CHECK(r.error().line == 7);
    CHECK(r.error().message.find(c.says) != std::string::npos);
  }
  // Messages quote unprintable bytes escaped and long labels cut.
  const auto nul = normalize_label(std::string("a\0b", 3), "style", "x.bvh");
  CHECK(nul.error().message.find("a\\x00b") != std::string::npos);
  const auto longer = normalize_label(std::string(1000, 'A') + "!", "style", "x.bvh");
  CHECK(longer.error().message.size() < 200);
}

TEST_CASE("corpus labels: clip names keep case and allow dots but no separators") {
  CHECK(validate_clip_name("dataset-1_bow_active_001", "x").ok());
  CHECK(validate_clip_name("Walk.v2", "x").ok());
  for (const std::string bad : {"", ".hidden", "a/b", "a b", "..", "a\\b", "-x", "\xff"}) {
    CAPTURE(bad);
    CHECK(!validate_clip_name(bad, "x").ok());
  }
  CHECK(!validate_clip_name(std::string(129, 'a'), "x").ok());
}

TEST_CASE("corpus template: Bandai names split with '-' inside labels and '_' between them") {
  CHECK(split(kBandai, "dataset-1_dance-short_normal_001.bvh") == "action=dance-short;style=normal;take=001;");
  CHECK(split(kBandai, "dataset-1_walk-back_not-confident_001.bvh") ==
        "action=walk-back;style=not-confident;take=001;");
  CHECK(split(kBandai, "dataset-1_bow_active_001.bvh") == "action=bow;style=active;take=001;");
  // The last placeholder runs to the trailing literal, so it may hold the separator.
  CHECK(split(kBandai, "dataset-1_walk_happy_001_b.bvh") == "action=walk;style=happy;take=001_b;");
  // Non-matching names.
  CHECK(split(kBandai, "dataset-2_bow_active_001.bvh") == "none");
  CHECK(split(kBandai, "dataset-1_bow_active_001.BVH") == "none");
  CHECK(split(kBandai, "dataset-1_bow_active.bvh") == "none");
  CHECK(split(kBandai, "dataset-1__active_001.bvh") == "none");   // empty action
  CHECK(split(kBandai, "dataset-1_bow_active_.bvh") == "none");   // empty take
  CHECK(split(kBandai, "dataset-1_.bvh") == "none");
  CHECK(split(kBandai, "") == "none");
  CHECK(split(kBandai, "dataset-1_bvh") == "none");  // prefix and suffix would overlap
}

TEST_CASE("corpus template: wildcards, literal-only and unusual templates") {
  CHECK(split("*_{action}_{style}.bvh", "cmu_run_happy.bvh") == "*=cmu;action=run;style=happy;");
  CHECK(split("{action}-{style}", "a-b-c") == "action=a;style=b-c;");
  CHECK(split("{action}", "anything") == "action=anything;");
  CHECK(split("{action}", "") == "none");
  CHECK(split("exact.bvh", "exact.bvh") == "");
  CHECK(split("exact.bvh", "exact.bvhx") == "none");
  CHECK(split("{a}..{b}", "x...y") == "a=x;b=.y;");  // shortest run up to the first ".."
  CHECK(split("ab{x}ba", "aba") == "none");
  CHECK(split("ab{x}ba", "abzba") == "x=z;");
  // Parse errors carry the column.
  const auto adjacent = NameTemplate::parse("{action}{style}");
  REQUIRE(!adjacent.ok());
  CHECK(adjacent.error().column == 9);
  CHECK(!NameTemplate::parse("{action").ok());
  CHECK(!NameTemplate::parse("action}").ok());
  CHECK(!NameTemplate::parse("{}").ok());
  CHECK(!NameTemplate::parse("{a b}").ok());
  CHECK(!NameTemplate::parse("{a}_{a}").ok());
  CHECK(!NameTemplate::parse("**").ok());
}

TEST_CASE("corpus template: long hostile names match in linear time") {
  // Counted in the matcher's byte comparisons, not in seconds: with one-byte literals
  // between the placeholders a linear scan makes at most about 2 per byte of the name
  // (a backtracking matcher would make ~n^2 / 2 on these).
  const auto steps = [](const std::string& tmpl, const std::string& name) {
    auto t = NameTemplate::parse(tmpl);
    REQUIRE(t.ok());
    std::size_t n = 0;
    (void)t->match(name, &n);
    CAPTURE(name.size());
    CHECK(n > 0);
    CHECK(n <= 2 * name.size() + tmpl.size());
    return n;
  };
  const std::string name = std::string(200000, '_') + ".bvh";
  const std::string near = "dataset-1_" + std::string(200000, 'a') + "_" + std::string(200000, 'b') + ".bvh";
  CHECK(split(kBandai, name) == "none");
  CHECK(split(kBandai, near) == "none");  // no third separator
  CHECK(split("{a}_{b}_{c}_{d}_{e}.x", std::string(300000, 'a') + ".x") == "none");
  CHECK(split("{a}_{b}_{c}_{d}_{e}.x", std::string(300000, '_') + ".x").starts_with("a=_;b=_;c=_;d=_;e=__"));
  steps(kBandai, name);
  CHECK(steps(kBandai, near) >= 400000);  // it did scan the name
  steps("{a}_{b}_{c}_{d}_{e}.x", std::string(300000, 'a') + ".x");
  steps("{a}_{b}_{c}_{d}_{e}.x", std::string(300000, '_') + ".x");
  // A longer literal costs at most its length per byte.
  const std::string ab = std::string(100000, 'a') + "ab";
  auto t = NameTemplate::parse("{x}aab{y}");
  REQUIRE(t.ok());
  std::size_t n = 0;
  CHECK(!t->match(ab, &n));
  CHECK(n <= 3 * ab.size());
}

TEST_CASE("corpus labeler: template rules and file-stem takes") {
  CHECK(!Labeler::from_template("{action}.bvh").ok());             // no {style}
  CHECK(!Labeler::from_template("{action}_{style}_{who}.bvh").ok());  // unknown placeholder
  CHECK(!Labeler::from_template("dir/{action}_{style}.bvh").ok());
  auto l = Labeler::from_template("{action}_{style}.bvh");
  REQUIRE(l.ok());
  const auto labels = l->label("/data/Walk_Happy.bvh");
  REQUIRE_MESSAGE(labels.ok(), labels.error().to_string());
  CHECK(labels->action == "walk");
  CHECK(labels->style == "happy");
  CHECK(labels->take == "walk_happy");  // no {take}: the stem, lower-cased
  CHECK(labels->name == "Walk_Happy");
  const auto miss = l->label("/data/nounderscore.bvh");
  REQUIRE(!miss.ok());
  CHECK(miss.error().file == "/data/nounderscore.bvh");
  CHECK(miss.error().message.find("does not match the name template") != std::string::npos);
  const auto bad = l->label("/data/Kick!_x.bvh");
  REQUIRE(!bad.ok());
  CHECK(bad.error().message.find("'Kick!'") != std::string::npos);
  CHECK(!l->label("/data/a b_x.bvh").ok());
}

TEST_CASE("corpus csv: RFC 4180 quoting, CRLF, BOM, empty fields and line numbers") {
  const auto rows = parse_csv("\xEF\xBB\xBFpath,action\r\n\"a,b.bvh\",\"say \"\"hi\"\"\"\r\n\r\nx.bvh,\n\"multi\nline\",z\n", "l.csv");
  REQUIRE_MESSAGE(rows.ok(), rows.error().to_string());
  REQUIRE(rows->size() == 4);
  CHECK((*rows)[0].fields == std::vector<std::string>{"path", "action"});
  CHECK((*rows)[1].fields == std::vector<std::string>{"a,b.bvh", "say \"hi\""});
  CHECK((*rows)[1].line == 2);
  CHECK((*rows)[2].fields == std::vector<std::string>{"x.bvh", ""});
  CHECK((*rows)[2].line == 4);
  CHECK((*rows)[3].fields == std::vector<std::string>{"multi\nline", "z"});
  CHECK((*rows)[3].line == 5);
  struct Case {
    std::string text;
    int line, column;
  };
  const Case bad[] = {
      {"a,b\n\"open,c\n", 2, 1},    // never closed
      {"a,b\n\"x\"y,c\n", 2, 4},    // text after the closing quote
      {"a,b\nx\"y,c\n", 2, 2},      // quote inside an unquoted field
      {std::string("a,b\nx,\0\n", 8), 2, 3},  // NUL byte
  };
  for (const Case& c : bad) {
    CAPTURE(c.text);
    const auto r = parse_csv(c.text, "l.csv");
    REQUIRE(!r.ok());
    CHECK(r.error().file == "l.csv");
    CHECK(r.error().line == c.line);
    CHECK(r.error().column == c.column);
  }
}

TEST_CASE("corpus labeler: labels CSV with relative paths, optional take and errors by line") {
  test::TempDir dir("labels-csv");
  const std::string csv = (dir.path / "labels.csv").string();
  auto l = Labeler::from_csv_text("path,action,style,take\nclips/one.bvh,Walk,happy,1\n\"two, too.bvh\",run,sad,b\n", csv);
  REQUIRE_MESSAGE(l.ok(), l.error().to_string());
  const auto one = l->label((dir.path / "clips" / ".." / "clips" / "one.bvh").string());
  REQUIRE_MESSAGE(one.ok(), one.error().to_string());
  CHECK(one->action == "walk");
  CHECK(one->take == "1");
  CHECK(one->name == "one");
  // A listed file whose stem is no valid clip name is an error naming that file.
  const auto two = l->label((dir.path / "two, too.bvh").string());
  REQUIRE(!two.ok());
  CHECK(two.error().message.find("clip name") != std::string::npos);
  const auto other = l->label((dir.path / "other.bvh").string());
  REQUIRE(!other.ok());
  CHECK(other.error().message.find("not listed") != std::string::npos);

  // Columns by header name, take optional (the stem then).
  auto no_take = Labeler::from_csv_text("style,path,action\nangry,x.bvh,kick\n", csv);
  REQUIRE_MESSAGE(no_take.ok(), no_take.error().to_string());
  const auto x = no_take->label((dir.path / "x.bvh").string());
  REQUIRE_MESSAGE(x.ok(), x.error().to_string());
  CHECK(x->style == "angry");
  CHECK(x->take == "x");

  struct Case {
    std::string text;
    int line;
    const char* says;
  };
  const Case bad[] = {
      {"", 1, "empty"},
      {"path,action\na.bvh,walk\n", 1, "must name the columns"},
      {"path,action,style,mood\n", 1, "unknown column"},
      {"path,action,style,path\n", 1, "appears twice"},
      {"path,action,style\na.bvh,walk\n", 2, "2 fields"},
      {"path,action,style\na.bvh,walk,happy\nb.bvh,Kick!,happy\n", 3, "'Kick!'"},
      {"path,action,style\na.bvh,walk,happy\n./a.bvh,run,happy\n", 3, "listed twice"},
      {"path,action,style\n,walk,happy\n", 2, "empty path"},
      {"path,action,style\n\"a.bvh,walk,happy\n", 2, "never closed"},
  };
  for (const Case& c : bad) {
    CAPTURE(c.text);
    const auto r = Labeler::from_csv_text(c.text, csv);
    REQUIRE(!r.ok());
    CHECK(r.error().file == csv);
    CHECK(r.error().line == c.line);
    CHECK_MESSAGE(r.error().message.find(c.says) != std::string::npos, r.error().to_string());
  }
  // From a file on disk, and a missing file.
  std::ofstream(csv) << "path,action,style\nclips/one.bvh,walk,happy\n";
  auto from_file = Labeler::from_csv_file(csv);
  REQUIRE(from_file.ok());
  CHECK(from_file->label((dir.path / "clips/one.bvh").string()).ok());
  CHECK(!Labeler::from_csv_file((dir.path / "missing.csv").string()).ok());
}

TEST_CASE("corpus labels: SQL fragments, path pieces, control bytes and Unicode lookalikes are refused, shown escaped") {
  struct Case {
    std::string label;
    std::string shown;  // how the message quotes it
  };
  const Case cases[] = {
      {"'; DROP TABLE clips; --", "'; DROP TABLE clips; --"},
      {"x\" OR \"1\"=\"1", "x\" OR \"1\"=\"1"},
      {"../../etc", "../../etc"},
      {"/abs", "/abs"},
      {"a\\b", "a\\b"},
      {"..", ".."},
      {std::string("ok\0../x", 7), "ok\\x00../x"},
      {"line\nbreak", "line\\x0abreak"},
      {"tab\there", "tab\\x09here"},
      {"\xd0\xb0ngry", "\\xd0\\xb0ngry"},          // Cyrillic a (U+0430), looks like "angry"
      {"\xef\xbd\x81ngry", "\\xef\\xbd\\x81ngry"},  // fullwidth a (U+FF41)
      {"angry\xe2\x80\x8b", "angry\\xe2\\x80\\x8b"},  // zero-width space after it
      {"an\xcc\x81gry", "an\\xcc\\x81gry"},         // combining acute accent
      {"\x7f", "\\x7f"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.shown);
    const auto r = normalize_label(c.label, "style", "x.bvh", 3);
    REQUIRE(!r.ok());
    CHECK(r.error().code == ErrorCode::validation);
    CHECK(r.error().to_string().rfind("x.bvh:3: style label '" + c.shown + "': ", 0) == 0);
  }
  // Length: 64 is the most, whatever the characters.
  CHECK(normalize_label(std::string(64, 'a'), "action", "x").ok());
  const auto very_long = normalize_label(std::string(5000, 'a'), "action", "x");
  REQUIRE(!very_long.ok());
  CHECK(very_long.error().message.find("longer than 64") != std::string::npos);
  CHECK(very_long.error().message.size() < 200);
  // Clip names (file stems) follow their own rule, with the same escapes.
  CHECK(validate_clip_name("a'; DROP TABLE clips; --", "x").error().message.find("may only contain") !=
        std::string::npos);
  CHECK(!validate_clip_name("\xd0\xb0ngry", "x").ok());
  CHECK(!validate_clip_name("a\nb", "x").ok());
}
