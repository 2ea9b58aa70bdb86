// BVH reader/writer: both skeleton families, exact round trips, and every kind of
// malformed input gets an error naming the file, line and column.
#include <doctest/doctest.h>
#include <sys/stat.h>

#include <cmath>
#include <string>

#include "stylefill/bvh/reader.hpp"
#include "stylefill/bvh/writer.hpp"
#include "cli_support.hpp"
#include "corpus_support.hpp"
#include "support.hpp"

using namespace stylefill;
using namespace stylefill::bvh;
namespace fs = std::filesystem;

namespace {
const char* kTiny =
    "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Leg\n  {\n    OFFSET 0 -10 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 0 -10 0\n    }\n  }\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.0333333\n"
    "0 90 0 0 0 0 10 0 0\n"
    "1 90 0 0 0 0 20 0 0\n";

void check_same_document(const BvhDocument& a, const BvhDocument& b) {
  REQUIRE(a.joints.size() == b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    CHECK(a.joints[i].name == b.joints[i].name);
    CHECK(a.joints[i].parent == b.joints[i].parent);
    CHECK(a.joints[i].offset == b.joints[i].offset);
    CHECK(a.joints[i].channels == b.joints[i].channels);
    CHECK(a.joints[i].end_site == b.joints[i].end_site);
  }
  CHECK(a.frame_count == b.frame_count);
  CHECK(a.frame_time == b.frame_time);
  REQUIRE(a.frames.size() == b.frames.size());
  for (std::size_t k = 0; k < a.frames.size(); ++k) REQUIRE(a.frames[k] == b.frames[k]);
}

// Parses text that must fail; returns the error.
Error parse_error(const std::string& text, const ReaderLimits& limits = {}) {
  auto r = read_bvh(text, "bad.bvh", limits);
  REQUIRE_MESSAGE(!r.ok(), "expected an error for:\n" << text.substr(0, 200));
  return r.error();
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  REQUIRE(pos != std::string::npos);
  return s.replace(pos, from.size(), to);
}
}  // namespace

TEST_CASE("bvh: tiny document parses with hierarchy, channels, end site and frames") {
  auto r = read_bvh(kTiny, "tiny.bvh");
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
  const BvhDocument& d = *r;
  REQUIRE(d.joints.size() == 2);
  CHECK(d.joints[0].name == "Hips");
  CHECK(d.joints[1].parent == 0);
  CHECK(d.joints[1].offset == Vec3{0, -10, 0});
  REQUIRE(d.joints[1].end_site);
  CHECK((*d.joints[1].end_site)[1] == -10);
  CHECK(d.joints[0].channels[3] == Channel::Zrotation);
  CHECK(d.channel_count() == 9);
  CHECK(d.frame_count == 2);
  CHECK(d.frame_time == doctest::Approx(0.0333333));
  CHECK(d.frames[9] == 1.0);
  CHECK(d.frames[15] == 20.0);
}

TEST_CASE("bvh: CMU-style fixture (tabs, CRLF, trailing spaces, zero-length bones, 120 fps)") {
  auto r = read_bvh_file(test::fixture("cmu_small.bvh").string());
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
  CHECK(r->joints.size() == 8);
  CHECK(r->joints[0].channels.size() == 6);
  CHECK(r->joints[0].channels[3] == Channel::Zrotation);
  CHECK(r->joints[0].channels[4] == Channel::Yrotation);
  CHECK(r->joints[1].offset == Vec3{0, 0, 0});
  CHECK(r->channel_count() == 27);
  CHECK(1.0 / r->frame_time == doctest::Approx(120.0).epsilon(1e-3));
  auto again = read_bvh(write_bvh(*r), "rewritten.bvh");
  REQUIRE(again.ok());
  check_same_document(*r, *again);
}

TEST_CASE("bvh: zero-channel joints and any channel order are accepted") {
  std::string text = replace(kTiny, "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 0");
  text = replace(text, "0 90 0 0 0 0 10 0 0\n1 90 0 0 0 0 20 0 0\n", "0 90 0 0 0 0\n1 90 0 0 0 0\n");
  auto r = read_bvh(text, "zero.bvh");
  REQUIRE_MESSAGE(r.ok(), r.error().to_string());
  CHECK(r->joints[1].channels.empty());
  std::string text2 = replace(kTiny, "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Yrotation Zrotation Xrotation");
  auto r2 = read_bvh(text2, "order.bvh");
  REQUIRE(r2.ok());
  CHECK(r2->joints[1].channels[0] == Channel::Yrotation);
}

TEST_CASE("bvh: every Bandai-Namco clip reads, and write -> read reproduces it exactly") {
  const auto files = test::bandai_files();
  if (files.empty()) return;
  CHECK(files.size() == 174);
  for (const auto& f : files) {
    auto r = read_bvh_file(f.string());
    REQUIRE_MESSAGE(r.ok(), r.error().to_string());
    CHECK(r->joints.size() == 22);
    CHECK(r->channel_count() == 132);
    CHECK(1.0 / r->frame_time == doctest::Approx(30.0).epsilon(1e-4));
    auto again = read_bvh(write_bvh(*r), f.filename().string());
    REQUIRE_MESSAGE(again.ok(), again.error().to_string());
    check_same_document(*r, *again);
  }
}

TEST_CASE("bvh: malformed inputs are errors with file, line, column and a reason") {
  struct Case {
    const char* what;
    std::string text;
    int line;          // expected line (0: do not check)
    const char* says;  // a phrase the message must contain
  };
  const std::string t = kTiny;
  std::string binary = std::string("HIERARCHY\nROOT Hips\n{\n") + std::string("\x01\x02\x03\xff\x00", 5);
  const std::vector<Case> cases = {
      {"empty file", "", 1, "empty"},
      {"truncated in hierarchy", t.substr(0, 60), 0, "file ends"},
      {"truncated in motion", t.substr(0, t.size() - 8), 17, "is larger than the data"},
      {"truncated after a frame", t.substr(0, t.find("1 90 0 0 0 0 20")), 0, "larger than the data"},
      {"non-numeric value", replace(t, "1 90 0 0 0 0 20", "1 90 0 zero 0 0 20"), 20, "expected a channel value"},
      {"too few values in a frame", replace(t, "1 90 0 0 0 0 20 0 0", "1 90 0 0 0 0 20 0"), 20, "has 8 values, expected 9"},
      {"too many values in a frame", replace(t, "0 90 0 0 0 0 10 0 0", "0 90 0 0 0 0 10 0 0 7"), 19, "more than 9 values"},
      {"Frames larger than data", replace(t, "Frames: 2", "Frames: 3") + "\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n", 0, "file ends after frame 2 of 3"},
      {"absurd Frames", replace(t, "Frames: 2", "Frames: 4000000000"), 17, "more than the limit of 16777216 values"},
      {"Frames beyond the file", replace(t, "Frames: 2", "Frames: 100000"), 17, "rest of the file can hold"},
      {"unknown channel", replace(t, "Zrotation Xrotation Yrotation\n    End", "Zrotation Xrotation Wrotation\n    End"), 9, "unknown channel 'Wrotation'"},
      {"unbalanced braces (missing)", replace(t, "    }\n  }\n}\n", "    }\n  }\n"), 0, "unbalanced"},
      {"unbalanced braces (extra)", replace(t, "}\nMOTION", "}\n}\nMOTION"), 16, "expected 'MOTION'"},
      {"binary garbage", binary, 4, "binary"},
      {"NaN value", replace(t, "1 90 0 0 0 0 20", "1 nan 0 0 0 0 20"), 20, "finite"},
      {"Inf value", replace(t, "1 90 0 0 0 0 20", "1 inf 0 0 0 0 20"), 20, "finite"},
      {"zero frame time", replace(t, "Frame Time: 0.0333333", "Frame Time: 0"), 18, "positive"},
      {"negative frame time", replace(t, "Frame Time: 0.0333333", "Frame Time: -0.1"), 18, "positive"},
      {"frame rate above 10 kHz", replace(t, "Frame Time: 0.0333333", "Frame Time: 1e-7"), 18, "frames per second"},
      {"huge channel value", replace(t, "1 90 0 0 0 0 20", "1 90 0 -1e308 0 0 20"), 20, "out of range"},
      {"huge OFFSET", replace(t, "OFFSET 0 -10 0\n    CHANNELS", "OFFSET 0 -1e10 0\n    CHANNELS"), 8, "out of range"},
      {"missing MOTION", t.substr(0, t.find("MOTION")), 0, "expected 'MOTION'"},
      {"bad channel count", replace(t, "CHANNELS 3 Z", "CHANNELS 7 Z"), 9, "channel count"},
      {"missing OFFSET", replace(t, "    OFFSET 0 -10 0\n    CHANNELS", "    CHANNELS"), 0, "OFFSET"},
      {"not a BVH at all", "hello world\n", 1, "expected 'HIERARCHY'"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const Error e = parse_error(c.text);
    CAPTURE(e.to_string());
    CHECK(e.file == "bad.bvh");
    CHECK(e.line > 0);
    CHECK(e.column > 0);
    if (c.line) CHECK(e.line == c.line);
    CHECK_MESSAGE(e.message.find(c.says) != std::string::npos, e.to_string());
  }
}

TEST_CASE("bvh: text in memory shorter than a byte order mark is an error, not a hang") {
  // fuzz_bvh found `t\0` (issue 13): skip_bom waited for a third byte that only a file
  // could bring. tests/fuzz-regressions/bvh/timeout-short-text-t-nul replays it.
  const std::vector<std::string> inputs = {std::string("t\0", 2), "t", "\n", "ab", "\xEF\xBB", "\xEF"};
  for (const std::string& text : inputs) {
    CAPTURE(text.size());
    const Error e = parse_error(text);
    CHECK(e.file == "bad.bvh");
    CHECK(e.line == (text == "\n" ? 2 : 1));
  }
  // The same bytes from a file take the streaming path and say the same.
  test::TempDir dir("bvh-short");
  for (const std::string& text : inputs) {
    test::write_text(dir.path / "short.bvh", text);
    const auto from_file = read_bvh_file((dir.path / "short.bvh").string());
    REQUIRE(!from_file.ok());
    CHECK(from_file.error().message == parse_error(text).message);
  }
}

TEST_CASE("bvh: deep nesting is refused without recursion") {
  std::string text = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
  const int depth = 100000;
  for (int i = 1; i < depth; ++i) text += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  for (int i = 0; i < depth; ++i) text += "}\n";
  text += "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
  const Error e = parse_error(text);
  CHECK(e.message.find("nesting deeper") != std::string::npos);
  ReaderLimits lim;
  lim.max_depth = 1 << 20;
  lim.max_joints = 1000;
  auto r = read_bvh(text, "deep.bvh", lim);
  REQUIRE(!r.ok());
  CHECK(r.error().message.find("more than 1000 joints") != std::string::npos);
}

TEST_CASE("bvh: huge token and file-size limits") {
  std::string text = "HIERARCHY\nROOT " + std::string(100000, 'a') + "\n{";
  CHECK(!read_bvh(text, "long.bvh").ok());
  ReaderLimits lim;
  lim.max_file_bytes = 10;
  auto r = read_bvh(kTiny, "big.bvh", lim);
  REQUIRE(!r.ok());
  CHECK(r.error().message.find("limit") != std::string::npos);
}

namespace {
// ROOT with `children` joints below it, each with an End Site, and one frame.
std::string wide_bvh(int children) {
  std::string text = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
  for (int i = 0; i < children; ++i)
    text += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n";
  return text + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
}
}  // namespace

TEST_CASE("bvh: 10,000 joints are refused at the 4,096-joint limit, and 4,096 are read") {
  const Error e = parse_error(wide_bvh(10000));
  CHECK(e.message == "more than 4096 joints");
  CHECK(e.line == 5 + 4095 * 8 + 1);  // refused where joint 4097 starts
  auto ok = read_bvh(wide_bvh(4095), "wide.bvh");
  REQUIRE_MESSAGE(ok.ok(), ok.error().to_string());
  CHECK(ok->joints.size() == 4096);
}

TEST_CASE("bvh: Frames claiming billions of frames is refused before anything is allocated") {
  for (const std::string frames : {"3000000000", "1e12", "2000000"}) {
    CAPTURE(frames);
    const Error e = parse_error(replace(kTiny, "Frames: 2", "Frames: " + frames));
    CHECK(e.line == 17);
    CHECK(e.message.find("more than the limit of 16777216 values in one clip") != std::string::npos);
  }
  // Within the value limit but beyond what the rest of the file can hold.
  CHECK(parse_error(replace(kTiny, "Frames: 2", "Frames: 1000")).message.find("rest of the file can hold") !=
        std::string::npos);
  ReaderLimits lim;
  lim.max_values = 17;
  auto r = read_bvh(kTiny, "t.bvh", lim);  // 2 frames x 9 channels = 18 values
  REQUIRE(!r.ok());
  CHECK(r.error().message.find("limit of 17 values") != std::string::npos);
}

TEST_CASE("bvh: a 1 GB file with a 1 GB line is refused after its first bytes, in bounded memory") {
  // 10^9 bytes (under the 1 GiB file limit) with no line break: a MiB of text, then a
  // hole that reads as zero bytes. The reader must stop at the first over-long token,
  // joint name or frame, without reading the file into memory.
  test::TempDir dir("bvh-huge");
  const std::uintmax_t size = 1000000000;
  const std::string mib(std::size_t{1} << 20, '1');
  struct Case {
    const char* what;
    std::string head;
    const char* says;
  };
  const Case cases[] = {
      {"token", "HIERARCHY\nROOT Hips\n{\nOFFSET " + mib, "token longer than 256 bytes"},
      {"joint name", "HIERARCHY\nROOT " + std::string(mib.size(), 'a'), "joint name longer than 256 bytes"},
      {"frame", replace(kTiny, "Frames: 2\nFrame Time: 0.0333333\n0 90 0 0 0 0 10 0 0\n1 90 0 0 0 0 20 0 0\n",
                        "Frames: 2\nFrame Time: 0.0333333\n") + [&] {
         std::string line;
         while (line.size() < mib.size()) line += "0 ";
         return line;
       }(), "has more than 9 values"},
  };
  for (const Case& c : cases) {
    const std::string what = c.what;
    CAPTURE(what);
    const fs::path file = dir.path / "huge.bvh";
    test::sparse_file(file, c.head, size);
    REQUIRE(fs::file_size(file) == size);
    std::string message;
    const auto child = test::run_in_child([&] {
      const auto r = read_bvh_file(file.string());
      if (r.ok()) return 2;
      return r.error().message.find(c.says) != std::string::npos && r.error().file == file.string() ? 0 : 1;
    });
    CHECK(child.code == 0);
    MESSAGE(what << ": peak RSS " << child.peak_rss_bytes / (1 << 20) << " MiB");
    CHECK(child.peak_rss_bytes < 100LL << 20);
    const auto r = read_bvh_file(file.string());  // the same here, for the message
    REQUIRE(!r.ok());
    CHECK_MESSAGE(r.error().message.find(c.says) != std::string::npos, r.error().to_string());
    CHECK(r.error().line > 0);
  }
}

TEST_CASE("bvh: files are read in pieces to the same result as text in memory, BOM and CRLF included") {
  test::TempDir dir("bvh-stream");
  // Frames long enough that tokens straddle the reader's 1 MiB window many times.
  std::string text = replace(kTiny, "Frames: 2", "Frames: 120000");
  std::string frames;
  for (int f = 0; f < 120000; ++f)
    frames += std::to_string(f) + ".125 90 -0.5 0 0 0 " + std::to_string(f % 360) + " 0 1e-3\r\n";
  text = replace(text, "0 90 0 0 0 0 10 0 0\n1 90 0 0 0 0 20 0 0\n", frames);
  text = "\xEF\xBB\xBF" + text;
  test::write_text(dir.path / "long.bvh", text);
  REQUIRE(text.size() > 3 * (std::size_t{1} << 20));
  auto from_file = read_bvh_file((dir.path / "long.bvh").string());
  REQUIRE_MESSAGE(from_file.ok(), from_file.error().to_string());
  auto from_text = read_bvh(text, "long.bvh");
  REQUIRE(from_text.ok());
  check_same_document(*from_file, *from_text);
  CHECK(from_file->frames[9 * 119999] == 119999.125);
  // An error late in the file has the same line and column either way.
  std::string bad = text;
  bad[bad.size() - 10] = 'x';
  test::write_text(dir.path / "bad.bvh", bad);
  const auto e_file = read_bvh_file((dir.path / "bad.bvh").string());
  const auto e_text = read_bvh(bad, (dir.path / "bad.bvh").string());
  REQUIRE(!e_file.ok());
  REQUIRE(!e_text.ok());
  CHECK(e_file.error().to_string() == e_text.error().to_string());
  CHECK(e_file.error().line == 120018);
  // Not regular files.
  REQUIRE(::mkfifo((dir.path / "pipe.bvh").c_str(), 0644) == 0);
  CHECK(read_bvh_file((dir.path / "pipe.bvh").string()).error().message == "is not a regular file");
  CHECK(read_bvh_file("/dev/zero").error().message == "is not a regular file");
  test::write_text(dir.path / "empty.bvh", "");
  CHECK(read_bvh_file((dir.path / "empty.bvh").string()).error().to_string() ==
        (dir.path / "empty.bvh").string() + ":1:1: file is empty");
}

TEST_CASE("bvh: joint names that cannot come back as they are are refused with line and column where import asks, read elsewhere") {
  struct Case {
    std::string text;
    int line;
    const char* says;
  };
  const std::string t = kTiny;
  ReaderLimits import;
  import.storable_joint_names = true;
  for (const Case& c : std::vector<Case>{
           {replace(t, "JOINT Leg", "JOINT Left Leg"), 6, "'Left Leg' contains whitespace"},
           {replace(t, "JOINT Leg", "JOINT Left\tLeg"), 6, "contains whitespace"},
           {replace(t, "JOINT Leg", "JOINT Leg\x01"), 6, "contains a byte outside printable ASCII"},
           {replace(t, "ROOT Hips", "ROOT Hips\xc3\xa9"), 2, "contains a byte outside printable ASCII"},
           {replace(t, "JOINT Leg", "JOINT " + std::string(129, 'a')), 6, "longer than 128"}}) {
    CAPTURE(c.says);
    const Error e = parse_error(c.text, import);
    CHECK(e.line == c.line);
    CHECK(e.column > 0);
    CHECK_MESSAGE(e.message.find(c.says) != std::string::npos, e.to_string());
    CHECK(e.message.find("rename the joint") != std::string::npos);
    // A stored corpus is read without the rule: clips imported under other rules stay readable.
    CHECK(read_bvh(c.text, "stored.bvh").ok());
  }
  // Path syntax is stored as it is (Mixamo's "mixamorig:Hips", MotionBuilder's
  // "Character1:Hips"), and written back the same.
  for (const std::string name : {"mixamorig:Hips", "Character1:Hips", "rig.L/arm[0]\\x", "a}b", "Leg_L-2"}) {
    CAPTURE(name);
    const auto r = read_bvh(replace(t, "ROOT Hips", "ROOT " + name), "ok.bvh", import);
    REQUIRE_MESSAGE(r.ok(), r.error().to_string());
    CHECK(r->joints[0].name == name);
    const auto back = read_bvh(write_bvh(*r), "back.bvh", import);
    REQUIRE(back.ok());
    CHECK(back->joints[0].name == name);
    CHECK(joint_name_problem(name) == "");
  }
  // '{' ends a name in the reader, so a document built in code with one cannot round-trip.
  CHECK(joint_name_problem("a{b") == "contains '{'");
  CHECK(joint_name_problem("a\x7f") != "");
  CHECK(joint_name_problem("") != "");
  CHECK(joint_name_problem(std::string(128, 'a')) == "");
}

TEST_CASE("bvh: duplicate joint names are refused") {
  const Error dup = parse_error(replace(kTiny, "JOINT Leg", "JOINT Hips"));
  CHECK(dup.message.find("duplicate joint name 'Hips'") != std::string::npos);
  CHECK(dup.line == 6);
}
