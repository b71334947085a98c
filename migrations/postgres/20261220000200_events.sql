-- The event log (issue 16, docs/events.md). Append-only: an event is
-- written once and never changed. `id` is assigned by the writer as
-- MAX(id) + 1 inside a transaction holding the chain's advisory lock
-- (pg_advisory_xact_lock, held to commit), not by a sequence: a sequence
-- hands out ids at insert, so a reader of "id > N" could miss a row
-- committed later with a smaller id. Under the lock, ids are commit order.
-- Decision, escalation, release and track events are written in the
-- transaction that appends their chain entries.
CREATE TABLE events (
    id           BIGINT PRIMARY KEY,
    type         TEXT NOT NULL,
    effective_at TIMESTAMPTZ NOT NULL,
    recorded_at  TIMESTAMPTZ NOT NULL,
    line_id      TEXT,
    section_id   TEXT,
    -- Set for facts several instances may report (a vortex going stale):
    -- the first report is kept, the others are not appended.
    dedupe_key   TEXT UNIQUE,
    payload      TEXT NOT NULL
);
CREATE INDEX events_by_section ON events (section_id, id);
CREATE INDEX events_by_line ON events (line_id, id);
CREATE TRIGGER events_append_only BEFORE UPDATE OR DELETE ON events
    FOR EACH ROW EXECUTE FUNCTION refuse_change();
CREATE TRIGGER events_no_truncate BEFORE TRUNCATE ON events
    FOR EACH STATEMENT EXECUTE FUNCTION refuse_change();

-- The status of each section as last reported by a section.status_changed
-- event: the scheduler compares the status it computes with it, and
-- replaces it only with a report computed from at least as much of the
-- chain (`chain_seq`) for a time at least as late (`computed_at`), in the
-- transaction that appends the event: of instances racing, one reports.
CREATE TABLE section_status_reported (
    section_id     TEXT PRIMARY KEY,
    line_id        TEXT NOT NULL,
    status         TEXT NOT NULL,
    has_governing  BOOLEAN NOT NULL,
    chain_seq      BIGINT NOT NULL,
    computed_at    TIMESTAMPTZ NOT NULL,
    event_id       BIGINT NOT NULL
);
