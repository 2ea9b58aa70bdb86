-- stylefill corpus, schema version 1 (PRAGMA user_version = 1).
-- Applied in one transaction by the v0 -> v1 migration in lib/src/corpus/schema.cpp,
-- which also sets user_version; a later version adds a migration step, never edits
-- this file's meaning for existing databases.
--
-- Labels (action, style, take) are lower-case [a-z0-9][a-z0-9_-]*, at most 64
-- characters, and clip names [A-Za-z0-9][A-Za-z0-9._-]*: export turns them into
-- folder and file names, so the CHECKs below repeat the rule the importer applies.

-- Key/value facts about the corpus. format = 'stylefill-corpus' marks our files;
-- neutral_style is the style every other style is transferred from.
CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
) STRICT;

INSERT INTO meta (key, value) VALUES ('format', 'stylefill-corpus');

-- Skeletons, deduplicated by content. hierarchy is the canonical HIERARCHY text
-- (bvh::write_hierarchy of motion::skeleton_document), hash its SHA-256 in hex.
CREATE TABLE skeletons (
  id            INTEGER PRIMARY KEY,
  hash          TEXT NOT NULL UNIQUE CHECK (length(hash) = 64),
  joint_count   INTEGER NOT NULL CHECK (joint_count > 0),
  channel_count INTEGER NOT NULL CHECK (channel_count >= 0),
  hierarchy     TEXT NOT NULL
) STRICT;

-- Batch jobs of the runner; clips it generates point here.
CREATE TABLE jobs (
  id           INTEGER PRIMARY KEY,
  kind         TEXT NOT NULL,
  config       TEXT,                 -- JSON
  tool_version TEXT,
  started_at   TEXT,                 -- ISO-8601 UTC
  finished_at  TEXT,
  status       TEXT NOT NULL DEFAULT 'running'
               CHECK (status IN ('running', 'done', 'failed', 'interrupted')),
  counts       TEXT                  -- JSON
) STRICT;

-- One clip: labels, format facts and the channel values.
--
-- frames: little-endian IEEE-754 binary64, row-major [frame][channel], channels in
-- the skeleton's depth-first order (the order of a BVH MOTION line), so
-- length(frames) = 8 * frame_count * channel_count.
--
-- hash: SHA-256 (hex) of the canonical byte string
--   "stylefill-clip-v1\n" <skeleton hash> "\n" <frame_time, shortest round-trip
--   decimal (std::to_chars)> "\n" <frame_count> "\n" <channel_count> "\n" <frames>
-- Labels are not part of it: two clips with the same content are the same clip.
CREATE TABLE clips (
  id            INTEGER PRIMARY KEY,
  name          TEXT NOT NULL CHECK (length(name) BETWEEN 1 AND 128 AND name GLOB '[A-Za-z0-9]*'
                                    AND name NOT GLOB '*[^A-Za-z0-9._-]*'),
  action        TEXT NOT NULL CHECK (length(action) BETWEEN 1 AND 64 AND action GLOB '[a-z0-9]*'
                                    AND action NOT GLOB '*[^a-z0-9_-]*'),
  style         TEXT NOT NULL CHECK (length(style) BETWEEN 1 AND 64 AND style GLOB '[a-z0-9]*'
                                    AND style NOT GLOB '*[^a-z0-9_-]*'),
  take          TEXT NOT NULL CHECK (length(take) BETWEEN 1 AND 64 AND take GLOB '[a-z0-9]*'
                                    AND take NOT GLOB '*[^a-z0-9_-]*'),
  skeleton_id   INTEGER NOT NULL REFERENCES skeletons (id),
  frame_time    REAL NOT NULL CHECK (frame_time > 0),   -- seconds per frame
  fps           REAL NOT NULL CHECK (fps > 0),          -- 1 / frame_time, for queries
  frame_count   INTEGER NOT NULL CHECK (frame_count > 0),
  channel_count INTEGER NOT NULL CHECK (channel_count >= 0),
  frames        BLOB NOT NULL CHECK (length(frames) = 8 * frame_count * channel_count),
  hash          TEXT NOT NULL UNIQUE CHECK (length(hash) = 64),
  origin        TEXT NOT NULL CHECK (origin IN ('captured', 'generated')),
  source_path   TEXT,                                   -- the imported file, as given
  job_id        INTEGER REFERENCES jobs (id),
  created_at    TEXT NOT NULL,                          -- ISO-8601 UTC
  UNIQUE (action, style, take),
  UNIQUE (action, style, name)                          -- export path is unique
) STRICT;

-- Coverage groups by cell and origin without touching the table rows.
CREATE INDEX clips_cell ON clips (action, style, origin);
CREATE INDEX clips_skeleton ON clips (skeleton_id);
CREATE INDEX clips_job ON clips (job_id);

-- How a generated clip was made: one JSON document per clip.
CREATE TABLE provenance (
  clip_id  INTEGER PRIMARY KEY REFERENCES clips (id) ON DELETE CASCADE,
  document TEXT NOT NULL CHECK (json_valid(document))
) STRICT;
