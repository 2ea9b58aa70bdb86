-- stylefill corpus, schema version 3: the v2 -> v3 migration (lib/src/corpus/schema.cpp)
-- runs this after corpus-v2.sql. It adds one index and changes no table.

-- Every column of a clip's record but its frames, in id order. A clips row stores its
-- frames blob (about 190 KB for a 6 s Bandai clip) before hash, origin, job_id,
-- created_at and source_path, so reading those from the table walks the blob's overflow
-- pages: listing a 2,610-clip corpus read its 490 MB (0.28 s a time, several times a
-- fill). Corpus::list_clips and the other record reads scan this covering index instead
-- (0.02 s).
CREATE INDEX clips_record ON clips (id, origin, action, style, take, name, skeleton_id, frame_time, fps,
                                    frame_count, channel_count, hash, job_id, created_at, source_path);
