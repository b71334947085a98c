-- The dynamic check of a track (operations.md §3): job state and report.
-- Not a decision: escalations it finds are stored in `decisions`, linked by
-- `amends`. A row is written when the track is accepted and updated as the
-- check runs; `deadline` bounds it (a row still running after its deadline
-- was abandoned, e.g. by an instance that stopped).
CREATE TABLE dynamic_checks (
    id           TEXT PRIMARY KEY NOT NULL,
    radar_id     TEXT NOT NULL,
    vortex_id    TEXT NOT NULL,
    observed_at  TEXT NOT NULL,
    state        TEXT NOT NULL CHECK (state IN ('queued', 'running', 'done', 'refused', 'failed')),
    created_at   TEXT NOT NULL,
    updated_at   TEXT NOT NULL,
    deadline     TEXT NOT NULL,
    report       TEXT NOT NULL
);
CREATE INDEX dynamic_checks_by_track ON dynamic_checks (radar_id, vortex_id, observed_at);
