// base/fs: bounded reads that refuse what is not a regular file, and writes inside an
// open folder that never follow a symbolic link, even one swapped in after opening.
#include <doctest/doctest.h>
#include <sys/stat.h>

#include "corpus_support.hpp"
#include "stylefill/base/fs.hpp"

using namespace stylefill;
namespace fs = std::filesystem;

TEST_CASE("fs: read_file refuses FIFOs, devices, folders and files over the limit without blocking") {
  test::TempDir dir("fs-read");
  const fs::path fifo = dir.path / "pipe.bvh";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  // Without a writer, a blocking open of the FIFO would never return.
  for (const fs::path& p : {fifo, fs::path("/dev/zero"), dir.path}) {
    CAPTURE(p.string());
    const auto r = read_file(p.string());
    REQUIRE(!r.ok());
    CHECK(r.error().code == ErrorCode::io);
    CHECK(r.error().file == p.string());
    CHECK((r.error().message.find("not a regular file") != std::string::npos ||
           r.error().message.find("is a folder") != std::string::npos));
  }
  test::write_text(dir.path / "small", "0123456789");
  CHECK(*read_file((dir.path / "small").string()) == "0123456789");
  const auto big = read_file((dir.path / "small").string(), 9);
  REQUIRE(!big.ok());
  CHECK(big.error().message.find("9-byte limit") != std::string::npos);
  CHECK(!read_file((dir.path / "missing").string()).ok());
}

TEST_CASE("fs: a write through an open folder stays in it when its path is swapped for a link afterwards") {
  test::TempDir dir("fs-toctou");
  const fs::path inside = dir.path / "out" / "walk", outside = dir.path / "elsewhere";
  fs::create_directories(inside);
  fs::create_directories(outside);
  auto out = Dir::open((dir.path / "out").string(), /*follow_last=*/false);
  REQUIRE(out.ok());
  auto walk = out->subdir("walk", /*create=*/false);
  REQUIRE(walk.ok());
  // After the checks: the folder moves away and a link to elsewhere takes its name.
  fs::rename(inside, dir.path / "out" / "walk.moved");
  fs::create_directory_symlink(outside, inside);
  REQUIRE(walk->write_file_atomic("clip.bvh", "data\n").ok());
  CHECK(fs::is_empty(outside));
  CHECK(test::slurp(dir.path / "out" / "walk.moved" / "clip.bvh") == "data\n");
  // Opening the name again now meets the link and refuses it.
  const auto again = out->subdir("walk", /*create=*/true);
  REQUIRE(!again.ok());
  CHECK(again.error().message.find("symbolic link") != std::string::npos);
  CHECK(again.error().file == (dir.path / "out" / "walk").string());
  CHECK(!Dir::open(inside.string(), /*follow_last=*/false).ok());
  CHECK(Dir::open(inside.string(), /*follow_last=*/true).ok());  // when asked to follow
  CHECK(fs::is_empty(outside));
}

TEST_CASE("fs: an atomic write replaces a link at its name instead of writing through it, and leaves no temporary file") {
  test::TempDir dir("fs-link");
  const fs::path victim = dir.path / "victim.txt";
  test::write_text(victim, "precious\n");
  fs::create_directories(dir.path / "out");
  fs::create_symlink(victim, dir.path / "out" / "a.bvh");
  fs::create_symlink(dir.path / "nowhere", dir.path / "out" / "dangling.bvh");
  auto out = Dir::open((dir.path / "out").string(), false);
  REQUIRE(out.ok());
  REQUIRE(out->write_file_atomic("a.bvh", "new\n").ok());
  REQUIRE(out->write_file_atomic("dangling.bvh", "new\n").ok());
  CHECK(test::slurp(victim) == "precious\n");
  CHECK(!fs::exists(dir.path / "nowhere"));
  for (const char* name : {"a.bvh", "dangling.bvh"}) {
    CHECK(fs::is_regular_file(fs::symlink_status(dir.path / "out" / name)));
    CHECK(test::slurp(dir.path / "out" / name) == "new\n");
  }
  // A folder at the name is refused, and nothing is left behind.
  fs::create_directories(dir.path / "out" / "taken.bvh");
  const Status st = out->write_file_atomic("taken.bvh", "x");
  REQUIRE(!st.ok());
  CHECK(st.error().message.find("is a folder") != std::string::npos);
  // remove_file removes a link, never its target.
  fs::create_symlink(victim, dir.path / "out" / "manifest.json");
  REQUIRE(out->remove_file("manifest.json").ok());
  CHECK(!fs::exists(fs::symlink_status(dir.path / "out" / "manifest.json")));
  CHECK(test::slurp(victim) == "precious\n");
  CHECK(!out->remove_file("taken.bvh").ok());
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path / "out")) {
    CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
    ++entries;
  }
  CHECK(entries == 3);
}
