-- Decisions: append-only, chained by hash. Each row's hash is the SHA-256 of
-- the RFC 8785 canonical JSON of {"prev_hash", "record", "seq"}, where
-- `record` is the full decision (inputs, data versions, configuration, model
-- and software version, results, actor, request id). The indexed columns
-- repeat fields of the record for queries; the record is what is hashed.
CREATE TABLE decisions (
    seq             INTEGER PRIMARY KEY NOT NULL CHECK (seq >= 1),
    id              TEXT NOT NULL UNIQUE,
    kind            TEXT NOT NULL CHECK (kind IN ('recommendation', 'escalation', 'release')),
    section_id      TEXT,
    line_id         TEXT,
    radar_id        TEXT,
    vortex_id       TEXT,
    observed_at     TEXT,
    recommendation  TEXT NOT NULL CHECK (recommendation IN ('STOP', 'RESTRICT', 'CONTINUE', 'RELEASE')),
    speed_kmh       REAL,
    window_start    TEXT,
    window_end      TEXT,
    amends          TEXT,
    created_at      TEXT NOT NULL,
    record          TEXT NOT NULL,
    prev_hash       TEXT NOT NULL,
    hash            TEXT NOT NULL UNIQUE
);
CREATE INDEX decisions_by_section ON decisions (section_id, window_end);
CREATE INDEX decisions_by_vortex ON decisions (radar_id, vortex_id, observed_at);
CREATE INDEX decisions_by_amends ON decisions (amends);

CREATE TRIGGER decisions_no_update BEFORE UPDATE ON decisions
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only');
END;
CREATE TRIGGER decisions_no_delete BEFORE DELETE ON decisions
BEGIN
    SELECT RAISE(ABORT, 'decisions are append-only');
END;

-- Every track received, keyed by its identity, with the response returned:
-- a retry gets the stored response, a different body under the same
-- identity is a conflict. Append-only as well.
CREATE TABLE vortex_tracks (
    radar_id      TEXT NOT NULL,
    vortex_id     TEXT NOT NULL,
    observed_at   TEXT NOT NULL,
    body_hash     TEXT NOT NULL,
    body          TEXT NOT NULL,
    response      TEXT NOT NULL,
    received_at   TEXT NOT NULL,
    PRIMARY KEY (radar_id, vortex_id, observed_at)
);
CREATE TRIGGER vortex_tracks_no_update BEFORE UPDATE ON vortex_tracks
BEGIN
    SELECT RAISE(ABORT, 'vortex tracks are append-only');
END;
CREATE TRIGGER vortex_tracks_no_delete BEFORE DELETE ON vortex_tracks
BEGIN
    SELECT RAISE(ABORT, 'vortex tracks are append-only');
END;
