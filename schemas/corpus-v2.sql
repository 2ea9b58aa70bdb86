-- stylefill corpus, schema version 2: the v1 -> v2 migration (lib/src/corpus/schema.cpp)
-- runs this after corpus.sql. It adds the persistent analysis cache
-- (lib/include/stylefill/library/analysis_cache.hpp): derived data only. Every row can
-- be dropped at any time (`stylefill cache DB --clear`); a fill then recomputes it and
-- writes the same bytes. A reader (eval, plan, a shard, a dry run) never writes it.

-- One analysis of one captured clip per kind ('dofs': the clip decomposed into DOFs,
-- motion::decompose). key is the SHA-256 of everything the analysis read besides the
-- clip (tool version, settings, the rotation reference's bits); a row whose key differs
-- from what a run would compute is stale and replaced. checksum is the SHA-256 of
-- payload; a row that fails it is damaged, recomputed and replaced, never used.
CREATE TABLE analysis_cache (
  clip_id  INTEGER NOT NULL REFERENCES clips (id) ON DELETE CASCADE,
  kind     TEXT NOT NULL CHECK (kind IN ('dofs')),
  key      TEXT NOT NULL CHECK (length(key) = 64),
  payload  BLOB NOT NULL,
  checksum TEXT NOT NULL CHECK (length(checksum) = 64),
  PRIMARY KEY (clip_id, kind)
) STRICT;

-- The running sums of a skeleton topology's rotation reference
-- (motion::RotationReferenceBuilder) over its first `clips` reference members (its
-- neutral clips, library::reference_members) in canonical order, the last one last_id.
-- digest is the SHA-256 of those clips' (id, content hash) list: when the same clips
-- still come first, a fill adds only the members after them and gets the bits of
-- summing them all again. Otherwise the row is stale and rebuilt.
CREATE TABLE analysis_reference (
  topology TEXT PRIMARY KEY CHECK (length(topology) = 64),
  key      TEXT NOT NULL CHECK (length(key) = 64),
  last_id  INTEGER NOT NULL,
  clips    INTEGER NOT NULL CHECK (clips >= 0),
  digest   TEXT NOT NULL CHECK (length(digest) = 64),
  state    BLOB NOT NULL,
  checksum TEXT NOT NULL CHECK (length(checksum) = 64)
) STRICT;
