-- stylefill shard file, version 1: the output of `stylefill enhance --shard K/N`.
-- One SQLite file per shard, written once (a temporary file renamed into place when
-- complete), read by `stylefill merge`. It never holds captured clips: the corpus
-- it belongs to is named by corpus_state (enhance/shard.hpp, corpus_state_digest).

-- Key/value header. format = 'stylefill-shard', shard_version = '2'; tool_version and
-- git_commit of the build that ran it; settings_hash (SHA-256 of the transfer settings
-- JSON); corpus_state; plan_digest (enhance/shard.hpp, plan_digest); shard_index (K)
-- and shard_count (N); job_config (JSON, the job record's config); replaced_cells
-- (JSON [[action, style], ...], the cells whose generated clips a --regenerate replaces);
-- removed_clips (JSON [id, ...], the stale clips a --refresh deletes).
CREATE TABLE header (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
) STRICT;

-- Every work item of the whole plan (all shards), in the single run's write order.
CREATE TABLE items (
  seq        INTEGER PRIMARY KEY,
  shard      INTEGER NOT NULL CHECK (shard >= 1),
  action     TEXT NOT NULL,
  style      TEXT NOT NULL,
  input_id   INTEGER NOT NULL,   -- the neutral clip stylized (an id of the corpus)
  input_hash TEXT NOT NULL
) STRICT;

-- The generated clips of this shard's items. frames and hash as in the corpus's
-- clips table (schemas/corpus.sql); provenance is the document with job_id 0 in its
-- volatile part (the merge's job replaces it).
CREATE TABLE clips (
  seq           INTEGER PRIMARY KEY REFERENCES items (seq),
  name          TEXT NOT NULL,
  action        TEXT NOT NULL,
  style         TEXT NOT NULL,
  take          TEXT NOT NULL,
  frame_time    REAL NOT NULL,
  frame_count   INTEGER NOT NULL,
  channel_count INTEGER NOT NULL,
  frames        BLOB NOT NULL,
  hash          TEXT NOT NULL,
  provenance    TEXT NOT NULL
) STRICT;
