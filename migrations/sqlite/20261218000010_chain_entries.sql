-- The audit chain covers what the service serves from storage besides the
-- decisions (operations.md §6): each track received (its receipt) and each
-- master-data version is an entry of the chain too, in the same table and
-- the same sequence. Their records are `src/audit/entry.rs`; the store
-- checks a receipt or a master-data body against its entry whenever it
-- reads one. Receipts and versions stored before this migration are
-- brought under the chain by the service when it migrates (entries marked
-- `backfilled`).
--
-- New here: kinds `track` and `master_data`, whose `recommendation` is
-- NULL; a `document` column naming a master-data entry's version
-- (`kind/id/version`); at most one entry per track identity and per
-- document version. SQLite cannot change a CHECK constraint in place, so
-- the table is rebuilt; DROP TABLE fires no trigger, and the append-only
-- triggers are created again on the new table.

CREATE TABLE decisions_v2 (
    seq             INTEGER PRIMARY KEY NOT NULL CHECK (seq >= 1),
    id              TEXT NOT NULL UNIQUE,
    kind            TEXT NOT NULL CHECK (kind IN ('recommendation', 'escalation', 'release', 'track', 'master_data')),
    section_id      TEXT,
    line_id         TEXT,
    radar_id        TEXT,
    vortex_id       TEXT,
    observed_at     TEXT,
    recommendation  TEXT CHECK (recommendation IN ('STOP', 'RESTRICT', 'CONTINUE', 'RELEASE')),
    speed_kmh       REAL,
    window_start    TEXT,
    window_end      TEXT,
    amends          TEXT,
    created_at      TEXT NOT NULL,
    record          TEXT NOT NULL,
    prev_hash       TEXT NOT NULL,
    hash            TEXT NOT NULL UNIQUE,
    document        TEXT,
    CHECK ((kind IN ('track', 'master_data')) = (recommendation IS NULL))
);
INSERT INTO decisions_v2 (seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at,
    recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash)
SELECT seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at,
    recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash
FROM decisions;
DROP TABLE decisions;
ALTER TABLE decisions_v2 RENAME TO decisions;

CREATE INDEX decisions_by_section ON decisions (section_id, window_end);
CREATE INDEX decisions_by_vortex ON decisions (radar_id, vortex_id, observed_at);
CREATE INDEX decisions_by_amends ON decisions (amends);
CREATE UNIQUE INDEX decisions_one_track_entry ON decisions (radar_id, vortex_id, observed_at)
    WHERE kind = 'track';
CREATE UNIQUE INDEX decisions_one_document_entry ON decisions (document)
    WHERE kind = 'master_data';

CREATE TRIGGER decisions_no_update BEFORE UPDATE ON decisions
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only');
END;
CREATE TRIGGER decisions_no_delete BEFORE DELETE ON decisions
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only');
END;
-- As migration 20261218000001 closed REPLACE on the old table, for every
-- unique key of the new one.
CREATE TRIGGER decisions_no_replace BEFORE INSERT ON decisions
WHEN EXISTS (SELECT 1 FROM decisions WHERE seq = NEW.seq OR id = NEW.id OR hash = NEW.hash
             OR (NEW.kind = 'track' AND kind = 'track' AND radar_id = NEW.radar_id
                 AND vortex_id = NEW.vortex_id AND observed_at = NEW.observed_at)
             OR (NEW.kind = 'master_data' AND kind = 'master_data' AND document = NEW.document))
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only: the key is already stored');
END;
