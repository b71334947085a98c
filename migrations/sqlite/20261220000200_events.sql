-- The event log (issue 16, docs/events.md). Append-only: an event is
-- written once and never changed. `id` is assigned by the writer as
-- MAX(id) + 1 inside the transaction that holds the write lock (BEGIN
-- IMMEDIATE, which also serialises chain appends), so ids are commit
-- order and a reader of "id > N" never misses a row committed later.
-- Decision, escalation, release and track events are written in the
-- transaction that appends their chain entries.
CREATE TABLE events (
    id           INTEGER PRIMARY KEY NOT NULL,
    type         TEXT NOT NULL,
    effective_at TEXT NOT NULL,
    recorded_at  TEXT NOT NULL,
    line_id      TEXT,
    section_id   TEXT,
    -- Set for facts several instances may report (a vortex going stale):
    -- the first report is kept, the others are not appended.
    dedupe_key   TEXT UNIQUE,
    payload      TEXT NOT NULL
);
CREATE INDEX events_by_section ON events (section_id, id);
CREATE INDEX events_by_line ON events (line_id, id);
CREATE TRIGGER events_no_update BEFORE UPDATE ON events
BEGIN
    SELECT RAISE(ABORT, 'events are append-only');
END;
CREATE TRIGGER events_no_delete BEFORE DELETE ON events
BEGIN
    SELECT RAISE(ABORT, 'events are append-only');
END;
CREATE TRIGGER events_no_replace BEFORE INSERT ON events
WHEN EXISTS (SELECT 1 FROM events WHERE id = NEW.id)
BEGIN
    SELECT RAISE(ABORT, 'events are append-only: the key is already stored');
END;

-- The status of each section as last reported by a section.status_changed
-- event: the scheduler compares the status it computes with it, and
-- replaces it only with a report computed from at least as much of the
-- chain (`chain_seq`) for a time at least as late (`computed_at`), in the
-- transaction that appends the event: of instances racing, one reports.
CREATE TABLE section_status_reported (
    section_id     TEXT PRIMARY KEY NOT NULL,
    line_id        TEXT NOT NULL,
    status         TEXT NOT NULL,
    has_governing  INTEGER NOT NULL,
    chain_seq      INTEGER NOT NULL,
    computed_at    TEXT NOT NULL,
    event_id       INTEGER NOT NULL
);
