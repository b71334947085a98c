-- Append-only in the schema itself, whatever the statement (issue 13).
--
-- `INSERT OR REPLACE` / `REPLACE INTO` (and an UPSERT or `UPDATE OR
-- REPLACE` that meets a unique key) resolve the conflict by deleting the
-- stored row, and SQLite fires no DELETE trigger for that deletion unless
-- the connection has `PRAGMA recursive_triggers = ON`
-- (https://sqlite.org/lang_conflict.html, REPLACE). The service's
-- connections set that pragma, but anyone with the file may not: so a
-- BEFORE INSERT trigger refuses a row whose key (any unique key) is already
-- stored, before conflict resolution runs. A plain INSERT of a stored key is
-- refused the same way; the store maps the message's "already stored" to a
-- conflict, as it maps a unique violation.
--
-- `master_data` versions are kept forever (a decision names the versions it
-- used) and had no protection at all: UPDATE, DELETE and replacing
-- INSERTs are refused as for the other two tables.
--
-- What no trigger can refuse: DDL (DROP TRIGGER, DROP TABLE) by someone
-- with the file. The hash chain (`tornado-guard audit verify`) finds a
-- changed or missing decision.

CREATE TRIGGER decisions_no_replace BEFORE INSERT ON decisions
WHEN EXISTS (SELECT 1 FROM decisions WHERE seq = NEW.seq OR id = NEW.id OR hash = NEW.hash)
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only: the key is already stored');
END;

CREATE TRIGGER vortex_tracks_no_replace BEFORE INSERT ON vortex_tracks
WHEN EXISTS (SELECT 1 FROM vortex_tracks WHERE radar_id = NEW.radar_id
             AND vortex_id = NEW.vortex_id AND observed_at = NEW.observed_at)
BEGIN
    SELECT RAISE(ABORT, 'vortex tracks are append-only: the key is already stored');
END;

CREATE TRIGGER master_data_no_update BEFORE UPDATE ON master_data
BEGIN
    SELECT RAISE(ABORT, 'master data versions are append-only');
END;
CREATE TRIGGER master_data_no_delete BEFORE DELETE ON master_data
BEGIN
    SELECT RAISE(ABORT, 'master data versions are append-only');
END;
CREATE TRIGGER master_data_no_replace BEFORE INSERT ON master_data
WHEN EXISTS (SELECT 1 FROM master_data WHERE kind = NEW.kind AND id = NEW.id
             AND version = NEW.version)
BEGIN
    SELECT RAISE(ABORT, 'master data versions are append-only: the key is already stored');
END;
