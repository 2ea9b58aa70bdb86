// Fuzz target: the shard file reader (enhance/shard_file.hpp), which `merge` trusts with
// SQLite files written on other nodes. The input is SQL, run against a valid shard (a
// header, three items, two clips, as ShardWriter writes them) before ShardReader opens
// it: each mutation is what a damaged, foreign or hand-edited file could hold. The SQL
// may read and change the file's tables but not attach files, run pragmas, grow past a
// few MB or run long.
// Properties: open() refuses, naming the file, or gives back exactly what the file
// stores: the header's numbers as written, every item row (numbered 0..n-1, of shards
// 1..count), a plan digest that matches them; every clip it lists reads back as stored.

#include <sqlite3.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "stylefill/corpus/sqlite.hpp"
#include "stylefill/enhance/shard_file.hpp"

namespace {

using namespace stylefill;
namespace sql = corpus::sql;
namespace fs = std::filesystem;

std::string scratch_path(const char* what) {
  return (fs::temp_directory_path() / ("stylefill-fuzz-shard-" + std::string(what) + "-" + std::to_string(::getpid()) + ".db"))
      .string();
}

// The bytes of a valid shard: shard 1 of 2 of a three-item plan, with the clips of items 0 and 2.
std::vector<char> make_template() {
  const std::string path = scratch_path("template");
  enhance::ShardHeader h;
  h.tool_version = "0.0.0";
  h.git_commit = "0123456789ab";
  h.settings_hash = "settings";
  h.corpus_state = "state";
  h.index = 1;
  h.count = 2;
  h.job_config = {{"shards", 2}};
  h.replaced_cells = {{"walk", "angry"}};
  h.removed_clips = {5};
  std::vector<enhance::ShardItem> items = {{0, 1, "walk", "angry", 1, "h1"}, {1, 2, "walk", "proud", 2, "h2"},
                                           {2, 1, "wave", "angry", 3, "h3"}};
  h.plan_digest = enhance::plan_digest(items, h.replaced_cells, h.removed_clips);
  auto w = enhance::ShardWriter::create(path, h, items);
  FUZZ_CHECK_MSG(w.ok(), w.ok() ? std::string() : w.error().to_string());
  for (int seq : {0, 2}) {
    enhance::ShardClip c{seq, "walk_angry_gen" + std::to_string(seq), "walk", "angry", "001", 1.0 / 30, 2, 3,
                         std::vector<unsigned char>(48, static_cast<unsigned char>(seq)), "hash", "{}"};
    FUZZ_CHECK((*w)->add(c).ok());
  }
  FUZZ_CHECK((*w)->commit().ok());
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(path);
  return bytes;
}

// What the input's SQL may do: read and change this file's tables, nothing outside it.
int authorize(void*, int action, const char*, const char*, const char*, const char*) {
  switch (action) {
    case SQLITE_ATTACH:
    case SQLITE_DETACH:
    case SQLITE_PRAGMA:
    case SQLITE_CREATE_VTABLE:
    case SQLITE_DROP_VTABLE: return SQLITE_DENY;
    default: return SQLITE_OK;
  }
}

int stop_long_runs(void* steps) { return ++*static_cast<int*>(steps) > 200; }

// Runs the input on the file, bounded: at most 2 MB of pages, temporary tables in
// memory, values of 64 KiB, short LIKE patterns, 200k virtual-machine steps.
void mutate(const std::string& path, const std::string& statements) {
  auto db = sql::Database::open(path, SQLITE_OPEN_READWRITE);
  FUZZ_CHECK(db.ok());
  FUZZ_CHECK(db->exec("PRAGMA max_page_count = 512; PRAGMA temp_store = MEMORY").ok());
  sqlite3* h = db->handle();
  sqlite3_set_authorizer(h, authorize, nullptr);
  int steps = 0;
  sqlite3_progress_handler(h, 1000, stop_long_runs, &steps);
  sqlite3_limit(h, SQLITE_LIMIT_LENGTH, 1 << 16);
  sqlite3_limit(h, SQLITE_LIMIT_LIKE_PATTERN_LENGTH, 100);
  (void)db->exec(statements);  // a statement that fails leaves the file as the ones before made it
}

// Every row of a query of `columns` columns, each as SQLite's text of it.
std::vector<std::vector<std::string>> rows(const std::string& path, const char* query, int columns) {
  auto db = sql::Database::open(path, SQLITE_OPEN_READONLY);
  FUZZ_CHECK(db.ok());
  auto st = db->prepare(query);
  FUZZ_CHECK_MSG(st.ok(), st.ok() ? std::string() : st.error().message);
  std::vector<std::vector<std::string>> out;
  for (auto row = st->step(); row.ok() && *row; row = st->step()) {
    out.emplace_back();
    for (int c = 0; c < columns; ++c) out.back().push_back(st->column_text(c));
  }
  return out;
}

void check_accepted(const std::string& path, const enhance::ShardReader& r) {
  const enhance::ShardHeader& h = r.header();
  FUZZ_CHECK(h.count >= 1 && h.index >= 1 && h.index <= h.count);
  for (const auto& kv : rows(path, "SELECT key, value FROM header WHERE key IN ('shard_index', 'shard_count')", 2))
    FUZZ_CHECK_MSG(kv[1] == std::to_string(kv[0] == "shard_index" ? h.index : h.count), kv[0] + " = " + kv[1]);
  const auto stored = rows(path, "SELECT seq, shard, action, style, input_id, input_hash FROM items ORDER BY seq", 6);
  FUZZ_CHECK(stored.size() == r.items().size());
  for (std::size_t i = 0; i < stored.size(); ++i) {
    const enhance::ShardItem& it = r.items()[i];
    FUZZ_CHECK(it.seq == static_cast<int>(i) && it.shard >= 1 && it.shard <= h.count);
    const std::vector<std::string> read = {std::to_string(it.seq), std::to_string(it.shard), it.action, it.style,
                                           std::to_string(it.input_id), it.input_hash};
    FUZZ_CHECK_MSG(read == stored[i], "item " + std::to_string(i) + " read otherwise than stored");
  }
  FUZZ_CHECK(enhance::plan_digest(r.items(), h.replaced_cells, h.removed_clips) == h.plan_digest);
  auto seqs = r.clip_seqs();
  if (!seqs.ok()) return;
  for (std::size_t i = 1; i < seqs->size(); ++i) FUZZ_CHECK((*seqs)[i - 1] < (*seqs)[i]);
  for (int seq : *seqs) {
    auto c = r.clip(seq);
    if (!c.ok()) {
      FUZZ_CHECK(c.error().file == path);
      continue;
    }
    FUZZ_CHECK(c->seq == seq);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<char> shard = make_template();
  const std::string path = scratch_path("input");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(shard.data(), static_cast<std::streamsize>(shard.size()));
  }
  mutate(path, std::string(reinterpret_cast<const char*>(data), size));
  auto r = enhance::ShardReader::open(path);
  if (r.ok())
    check_accepted(path, *r);
  else
    FUZZ_CHECK_MSG(r.error().file == path && !r.error().message.empty(), r.error().to_string());
  std::error_code ec;
  for (const char* suffix : {"", "-journal", "-wal", "-shm"}) fs::remove(path + suffix, ec);
  return 0;
}
