-- Decisions: append-only, chained by hash. Each row's hash is the SHA-256 of
-- the RFC 8785 canonical JSON of {"prev_hash", "record", "seq"}, where
-- `record` is the full decision (inputs, data versions, configuration, model
-- and software version, results, actor, request id). The indexed columns
-- repeat fields of the record for queries; the record is what is hashed.
-- Appends take an advisory lock, so instances sharing this database never
-- fork the chain; the primary key on seq would refuse a fork anyway.
CREATE TABLE decisions (
    seq             BIGINT PRIMARY KEY CHECK (seq >= 1),
    id              UUID NOT NULL UNIQUE,
    kind            TEXT NOT NULL CHECK (kind IN ('recommendation', 'escalation', 'release')),
    section_id      TEXT,
    line_id         TEXT,
    radar_id        TEXT,
    vortex_id       TEXT,
    observed_at     TIMESTAMPTZ,
    recommendation  TEXT NOT NULL CHECK (recommendation IN ('STOP', 'RESTRICT', 'CONTINUE', 'RELEASE')),
    speed_kmh       DOUBLE PRECISION,
    window_start    TIMESTAMPTZ,
    window_end      TIMESTAMPTZ,
    amends          UUID,
    created_at      TIMESTAMPTZ NOT NULL,
    record          TEXT NOT NULL,
    prev_hash       TEXT NOT NULL,
    hash            TEXT NOT NULL UNIQUE
);
CREATE INDEX decisions_by_section ON decisions (section_id, window_end);
CREATE INDEX decisions_by_vortex ON decisions (radar_id, vortex_id, observed_at);
CREATE INDEX decisions_by_amends ON decisions (amends);

CREATE FUNCTION refuse_change() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    RAISE EXCEPTION '% is append-only', TG_TABLE_NAME;
END;
$$;
CREATE TRIGGER decisions_append_only BEFORE UPDATE OR DELETE ON decisions
    FOR EACH ROW EXECUTE FUNCTION refuse_change();
CREATE TRIGGER decisions_no_truncate BEFORE TRUNCATE ON decisions
    FOR EACH STATEMENT EXECUTE FUNCTION refuse_change();

-- Every track received, keyed by its identity, with the response returned:
-- a retry gets the stored response, a different body under the same
-- identity is a conflict. Append-only as well.
CREATE TABLE vortex_tracks (
    radar_id      TEXT NOT NULL,
    vortex_id     TEXT NOT NULL,
    observed_at   TIMESTAMPTZ NOT NULL,
    body_hash     TEXT NOT NULL,
    body          TEXT NOT NULL,
    response      TEXT NOT NULL,
    received_at   TIMESTAMPTZ NOT NULL,
    PRIMARY KEY (radar_id, vortex_id, observed_at)
);
CREATE TRIGGER vortex_tracks_append_only BEFORE UPDATE OR DELETE ON vortex_tracks
    FOR EACH ROW EXECUTE FUNCTION refuse_change();
CREATE TRIGGER vortex_tracks_no_truncate BEFORE TRUNCATE ON vortex_tracks
    FOR EACH STATEMENT EXECUTE FUNCTION refuse_change();
