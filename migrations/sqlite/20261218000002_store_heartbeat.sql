-- The readiness write probe (issue 13): `/readyz` commits this instance's
-- row in its own transaction, so a database that answers reads but cannot
-- write (a read-only file, a full disk) makes the instance not ready.
-- One row per running store; rows of stores silent for a day are removed
-- by the probe itself. Nothing else reads or writes this table.
CREATE TABLE store_heartbeat (
    instance_id  TEXT PRIMARY KEY NOT NULL,
    beat_at      TEXT NOT NULL
);
